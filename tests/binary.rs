//! Binary checkpoints: lossless against the JSON form (a learner loaded
//! from its bytes saves to the same JSON and learns on identically), and
//! refused when damaged, cut or of another kind.

use utree::policy::binary::is_binary;
use utree::prelude::*;
use utree_envs::classic::{CartPole, CliffWalking};

fn sands() -> (CartPole, UTree<AnyCriterion, UnbiasedStore>) {
    let mut env = CartPole::new();
    let params = UTreeParams::for_budget(100).check().unwrap();
    let crit = AnyCriterion::Sands(Sands::new(0.1).unwrap());
    let mut a = UTree::new(env.spec(), params, crit).unwrap();
    train(&mut env, &mut a, 100, 1, 100, |_, _, _| {}).unwrap();
    (env, a)
}

#[test]
fn a_tree_checkpoint_round_trips_losslessly_and_learns_on_alike() {
    let (mut env, a) = sands();
    let bytes = a.to_bytes().unwrap();
    assert!(is_binary(&bytes));
    let json = a.to_json().unwrap();
    assert!(
        bytes.len() * 2 < json.len(),
        "{} bytes against {}",
        bytes.len(),
        json.len()
    );
    let mut b = UTree::<AnyCriterion, UnbiasedStore>::from_bytes(&bytes).unwrap();
    assert_eq!(b.to_json().unwrap(), json);
    let mut a = a;
    train(&mut env, &mut a, 20, 7, 100, |_, _, _| {}).unwrap();
    train(&mut env, &mut b, 20, 7, 100, |_, _, _| {}).unwrap();
    assert_eq!(a.to_json().unwrap(), b.to_json().unwrap());
}

#[test]
fn biased_trees_and_tables_round_trip() {
    let mut env = CliffWalking::new();
    let params = UTreeParams::for_budget(50).check().unwrap();
    let mut k: UTree<Ks, BiasedStore> = UTree::new(env.spec(), params, Ks::new()).unwrap();
    train(&mut env, &mut k, 50, 2, 100, |_, _, _| {}).unwrap();
    let back = UTree::<Ks, BiasedStore>::from_bytes(&k.to_bytes().unwrap()).unwrap();
    assert_eq!(back.to_json().unwrap(), k.to_json().unwrap());
    let mut s = Sarsa::new(env.spec(), SarsaParams::default().check().unwrap()).unwrap();
    train(&mut env, &mut s, 50, 2, 100, |_, _, _| {}).unwrap();
    let back = Sarsa::from_bytes(&s.to_bytes().unwrap()).unwrap();
    assert_eq!(back.to_json().unwrap(), s.to_json().unwrap());
}

#[test]
fn damaged_cut_or_mismatched_binary_files_are_refused() {
    let (_, a) = sands();
    let bytes = a.to_bytes().unwrap();
    let load = |b: &[u8]| {
        UTree::<AnyCriterion, UnbiasedStore>::from_bytes(b)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    assert!(
        load(&bytes[..bytes.len() / 2]).contains("decompress"),
        "{}",
        load(&bytes[..bytes.len() / 2])
    );
    assert!(load(&bytes[..10]).contains("header's length"));
    assert!(load(b"{\"header\":{}}").contains("UTREEBIN"));
    // A flipped bit in the header: its JSON breaks or its checksum does.
    let mut h = bytes.clone();
    h[20] ^= 0x01;
    assert!(UTree::<AnyCriterion, UnbiasedStore>::from_bytes(&h).is_err());
    // Another store, another kind.
    let e = UTree::<AnyCriterion, BiasedStore>::from_bytes(&bytes)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("unbiased store"), "{e}");
    let e = Sarsa::from_bytes(&bytes).err().unwrap().to_string();
    assert!(e.contains("not a flat SARSA checkpoint"), "{e}");
    // A body compressed from other data under this header: the checksum.
    let len = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
    let mut other = bytes[..12 + len].to_vec();
    other.extend_from_slice(&zstd::bulk::compress(b"\x80", 3).unwrap());
    assert!(load(&other).contains("checksum"), "{}", load(&other));
}
