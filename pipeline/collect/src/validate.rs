//! Validation by replay: a submitted recording is replayed natively through
//! the client's own session (`homeseek_client::verify`, bit for bit), then
//! held to the paper's collection rule, and flagged for a researcher's look
//! when the participant stalled, idled or went in circles.
//!
//! The collection rules are the paper's (supplementary "AMT Interface"),
//! looser than Habitat's evaluation on purpose, as Habitat-Web collected:
//! * **ObjectNav**: the participant submitted (STOP) standing within
//!   [`OBJECTNAV_REACH`] (1 m, horizontally) of a goal instance's box, or
//!   where Habitat's evaluation counts a success. Habitat's `Success` asks
//!   for STOP within 0.1 m (geodesic) of a view point of the goal, and view
//!   points lie up to about 1 m from the object's surface plus the agent's
//!   radius, so each rule accepts stops the other does not; the paper
//!   collected with the first and evaluated with the second, and the
//!   report gives both.
//! * **Pick-and-Place**: STOP with nothing held and the object within 0.7 m
//!   of the receptacle's centre and above its placement surface: the task's
//!   own `Success`, which is this rule.

use homeseek_client::{AssetHashes, EpisodeSpec, Recording, verify};
use homeseek_geometry::math::Point3;
use homeseek_tasks::SceneContext;
use serde::Serialize;

use crate::store::Validation;

/// How near a goal instance an ObjectNav participant must stop (metres,
/// horizontal distance to its box): "within 1 m of the object".
pub const OBJECTNAV_REACH: f32 = 1.0;
/// A gap between two steps' client times longer than this is idling (ms).
pub const IDLE_MS: f64 = 30_000.0;
/// This many blocked moves in a row is a stall.
pub const STALL_COLLISIONS: usize = 20;
/// Walking into one 0.5 m cell facing one way this many separate times is a
/// loop (turning and looking in place is looking around, not a loop).
pub const LOOP_VISITS: usize = 4;

/// What validating a recording found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The recording.
    pub recording_id: String,
    /// Steps replayed bit for bit (0 when the replay failed).
    pub steps: usize,
    /// Whether the paper's collection rule holds.
    pub collection_success: bool,
    /// Habitat's evaluation success (1 or 0) and SPL.
    pub habitat_success: f32,
    /// Habitat's SPL.
    pub spl: f32,
    /// Why a human should look (stalls, idling, loops).
    pub flags: Vec<String>,
    /// The verdict.
    #[serde(skip)]
    pub validation: Validation,
}

/// Replays `recording` on `ctx` (whose digests are `hashes`) and judges it.
pub fn validate(ctx: &SceneContext, hashes: &AssetHashes, recording: &Recording) -> Report {
    let id = recording.header.recording_id.clone();
    let mut report = Report {
        recording_id: id,
        steps: 0,
        collection_success: false,
        habitat_success: 0.0,
        spl: 0.0,
        flags: Vec::new(),
        validation: Validation::Pending,
    };
    let v = match verify(ctx, hashes, recording) {
        Ok(v) => v,
        Err(e) => {
            report.validation = Validation::Invalid(format!("does not replay: {e}"));
            return report;
        }
    };
    report.steps = v.steps;
    report.habitat_success = v.result.success;
    report.spl = v.result.spl;
    let steps = recording.steps();
    let stopped = v.finished && steps.last().is_some_and(|s| s.action == "STOP");
    if !stopped {
        report.validation =
            Validation::Invalid("the episode did not end with Submit (STOP)".into());
        return report;
    }
    let last = steps
        .last()
        .and_then(|s| s.agent_state.as_ref())
        .map(|a| Point3::from(a.position));
    report.collection_success = match &recording.episode {
        EpisodeSpec::ObjectNav(e) => {
            v.result.success > 0.0
                || last.is_some_and(|p| {
                    e.goals.iter().any(|g| {
                        ctx.scene
                            .object(g.object_id)
                            .is_some_and(|o| horizontal_distance(&o.aabb, &p) <= OBJECTNAV_REACH)
                    })
                })
        }
        EpisodeSpec::PickPlace(_) => v.result.success > 0.0,
    };
    report.flags = flags(recording);
    report.validation = if !report.collection_success {
        Validation::Invalid(match recording.episode {
            EpisodeSpec::ObjectNav(_) => {
                format!("submitted farther than {OBJECTNAV_REACH} m from every goal")
            }
            EpisodeSpec::PickPlace(_) => "the object is not on the receptacle".to_string(),
        })
    } else if report.flags.is_empty() {
        Validation::Valid
    } else {
        Validation::Flagged(report.flags.join("; "))
    };
    report
}

/// Horizontal distance from `p` to the box (0 inside it).
fn horizontal_distance(b: &homeseek_geometry::Aabb, p: &Point3) -> f32 {
    let dx = (b.min.x - p.x).max(0.0).max(p.x - b.max.x);
    let dz = (b.min.z - p.z).max(0.0).max(p.z - b.max.z);
    (dx * dx + dz * dz).sqrt()
}

/// Stalls, idling and loops, in words.
fn flags(recording: &Recording) -> Vec<String> {
    let steps = recording.steps();
    let mut out = Vec::new();
    let times: Vec<f64> = steps
        .iter()
        .filter_map(|s| s.extra.get("timestamp").and_then(|t| t.as_f64()))
        .collect();
    if let Some((k, gap)) = times
        .windows(2)
        .enumerate()
        .map(|(k, w)| (k + 1, w[1] - w[0]))
        .filter(|&(_, gap)| gap > IDLE_MS)
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        out.push(format!("idle for {:.0} s before step {k}", gap / 1000.0));
    }
    let mut run = 0usize;
    let mut worst = (0usize, 0usize);
    for (k, s) in steps.iter().enumerate() {
        if s.collision == Some(true) {
            run += 1;
            if run > worst.0 {
                worst = (run, k);
            }
        } else {
            run = 0;
        }
    }
    if worst.0 >= STALL_COLLISIONS {
        out.push(format!(
            "{} blocked moves in a row up to step {}",
            worst.0, worst.1
        ));
    }
    // Entries, not steps: a straight walk stays in a cell for a few steps
    // and enters it once; a loop comes back into it.
    let mut visits = std::collections::BTreeMap::<(i64, i64, i64), usize>::new();
    let mut previous = None;
    for s in steps {
        let walked = matches!(s.action.as_str(), "MOVE_FORWARD" | "MOVE_BACKWARD")
            && s.collision != Some(true);
        if let (true, Some(a)) = (walked, &s.agent_state) {
            let [x, _, z] = a.position;
            let yaw = homeseek_geometry::math::quat_from_xyzw(a.rotation)
                .map_or(0.0, |q| homeseek_geometry::math::yaw_of(&q));
            let key = (
                (x / 0.5).floor() as i64,
                (z / 0.5).floor() as i64,
                (yaw.to_degrees() / 45.0).round().rem_euclid(8.0) as i64,
            );
            if previous != Some(key) {
                *visits.entry(key).or_default() += 1;
            }
            previous = Some(key);
        }
    }
    if let Some((_, n)) = visits.iter().max_by_key(|(_, n)| **n)
        && *n >= LOOP_VISITS
    {
        out.push(format!("walked into one spot facing one way {n} times"));
    }
    out
}
