//! One greedy episode of a learned policy, and its animated SVG (SMIL):
//! field, goals, robots, ball, with trails for viewers without animation.

use crate::api::{derive_seed, rng_from_seed, Env, Policy};
use std::fmt::Write as _;
use utree_envs::grid::Opponents;
use utree_envs::physics::{
    PhysicsConfig, PhysicsFootball, Snapshot, BALL_RADIUS, GOAL_DEPTH, GOAL_HALF_WIDTH, HALF_LENGTH, HALF_WIDTH,
    ROBOT_HALF,
};

/// Play one episode of a policy (no exploration, no learning) and record frames.
pub fn greedy_episode(cfg: PhysicsConfig, policy: &dyn Policy, seed: u64) -> Result<Vec<Snapshot>, String> {
    let mut env = PhysicsFootball::new(cfg).map_err(|e| e.to_string())?;
    let mut rng = rng_from_seed(derive_seed(seed, "render"));
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    let mut frames = vec![env.snapshot()];
    loop {
        let a = policy.act(&obs).map_err(|e| e.to_string())?;
        obs.clear();
        let s = env.step(a, &mut rng, &mut obs);
        frames.push(env.snapshot());
        if s.status.is_done() {
            return Ok(frames);
        }
    }
}

/// An animated SVG of an episode: field, goals, robots, ball (SMIL).
pub fn render_episode(frames: &[Snapshot], kind: Opponents) -> String {
    let scale = 400.0;
    let (w, h) = (
        2.0 * (HALF_LENGTH + GOAL_DEPTH + 0.05) * scale,
        2.0 * (HALF_WIDTH + 0.05) * scale,
    );
    let px = |x: f64| (x + HALF_LENGTH + GOAL_DEPTH + 0.05) * scale;
    let py = |y: f64| (HALF_WIDTH + 0.05 - y) * scale;
    let dur = frames.len() as f64 * 0.1;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{:.0}" viewBox="0 0 {w:.0} {:.0}">"##,
        h + 30.0,
        h + 30.0
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#2e7d32"/>"##);
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="white" stroke-width="3"/>"##,
        px(-HALF_LENGTH),
        py(HALF_WIDTH),
        2.0 * HALF_LENGTH * scale,
        2.0 * HALF_WIDTH * scale
    );
    for (x0, col) in [(-HALF_LENGTH - GOAL_DEPTH, "#ffeb3b"), (HALF_LENGTH, "#ef9a9a")] {
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{col}" stroke="white" stroke-width="2"/>"##,
            px(x0),
            py(GOAL_HALF_WIDTH),
            GOAL_DEPTH * scale,
            2.0 * GOAL_HALF_WIDTH * scale
        );
    }
    let _ = writeln!(
        s,
        r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="white" stroke-width="2"/>"##,
        px(0.0),
        py(HALF_WIDTH),
        px(0.0),
        py(-HALF_WIDTH)
    );
    let keys = |f: &dyn Fn(&Snapshot) -> String| frames.iter().map(f).collect::<Vec<_>>().join(";");
    // Trails, so that a still picture (a viewer without SMIL) shows the episode.
    let trail = |f: &dyn Fn(&Snapshot) -> (f64, f64)| {
        frames
            .iter()
            .map(|fr| {
                let (x, y) = f(fr);
                format!("{:.1},{:.1}", px(x), py(y))
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#90caf9" stroke-width="2" opacity="0.8"/>"##,
        trail(&|f: &Snapshot| (f.robots[0].0, f.robots[0].1))
    );
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="orange" stroke-width="2" stroke-dasharray="6 4" opacity="0.9"/>"##,
        trail(&|f: &Snapshot| f.ball)
    );
    let side = 2.0 * ROBOT_HALF * scale;
    for (i, col) in [(0usize, "#1565c0"), (1, "#c62828"), (2, "#c62828")] {
        let tr = keys(&|f: &Snapshot| {
            let (x, y, _) = f.robots[i];
            format!("{:.1},{:.1}", px(x), py(y))
        });
        let rot = keys(&|f: &Snapshot| format!("{:.1}", -f.robots[i].2.to_degrees()));
        let (x0, y0, h0) = frames.last().map(|f| f.robots[i]).unwrap_or_default();
        let _ = writeln!(
            s,
            r##"<g transform="translate({:.1},{:.1})"><animateTransform attributeName="transform" type="translate" values="{tr}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/><g transform="rotate({:.1})"><animateTransform attributeName="transform" type="rotate" values="{rot}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/><rect x="{:.1}" y="{:.1}" width="{side:.1}" height="{side:.1}" fill="{col}" stroke="black"/><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="white"/></g></g>"##,
            px(x0),
            py(y0),
            -h0.to_degrees(),
            -side / 2.0,
            -side / 2.0,
            side / 2.0 - 4.0,
            -side / 4.0,
            4.0,
            side / 2.0
        );
    }
    let bx = keys(&|f: &Snapshot| format!("{:.1}", px(f.ball.0)));
    let by = keys(&|f: &Snapshot| format!("{:.1}", py(f.ball.1)));
    let _ = writeln!(
        s,
        r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="orange" stroke="black"><animate attributeName="cx" values="{bx}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/><animate attributeName="cy" values="{by}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/></circle>"##,
        frames.last().map(|f| px(f.ball.0)).unwrap_or(0.0),
        frames.last().map(|f| py(f.ball.1)).unwrap_or(0.0),
        BALL_RADIUS * scale * 1.3
    );
    let _ = writeln!(
        s,
        r##"<text x="10" y="{:.0}" fill="white" font-family="sans-serif" font-size="12">greedy episode vs {kind} opponents: {} steps of 0.1 s; learner blue, ball orange (trails), target goal yellow</text>"##,
        h + 22.0,
        frames.len() - 1
    );
    s.push_str("</svg>\n");
    s
}
