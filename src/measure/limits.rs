//! The executable-limits measures of a motion on an arm with an [`Execution`]: per-joint
//! peaks against the limits, the smallest self-distance and link-to-obstacle distance,
//! and the binding (worst) violation.
//!
//! Over the samples `k = 0..n-1` of the f64 motion (arm joint order), per joint `d`:
//!
//! ```text
//! velocity      peak max_k |qd_kd|                                    at t_k
//! acceleration  peak max_k |qdd_kd|                                   at t_k
//! jerk          peak max_{k>=1} |(qdd_kd - qdd_{k-1,d}) / (t_k - t_{k-1})|   at t_k (the later sample)
//! torque        peak max_k |tau_d(q_k, qd_k, qdd_k)|                  at t_k (only with a TorqueModel)
//! ```
//!
//! A peak violates its limit when `peak > limit` (a NaN peak always does). With a
//! [`crate::arm::limits::DistanceModel`]: `self_distance = min_k` of the closest allowed
//! link pair (with its time and the pair), and for an obstacle target `link_clearance =
//! min_k` of the closest link to the box (with its link); the self-distance violates when
//! `< margin` (the collision margin), the link clearance when `< max(obstacle margin,
//! margin)` ([`clearance_margin`]: the reach's own margin holds for every moving link, not
//! only for the forearm the engines score).
//!
//! The **binding** violation is the worst one by `ratio`: `peak / limit` for a joint limit,
//! `1 + (margin - d) / 0.01 m` for a distance (1 cm short counts as 100 % over), `1 + (-m_q)
//! / 0.01 rad` for a position limit (margin `m_q < 0`). It is displayed as
//! `elbow torque 41.2 Nm > 38 Nm at t = 0.31 s`.

use crate::arm::limits::{LinkGap, PairGap};
use crate::arm::{Arm, Execution};
use crate::rollout::Trajectory;
use crate::task::Target;

use super::{ser_finite, ser_opt_finite, Motion};

/// One quantity's peak over a motion and its limit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Peak {
    /// Largest absolute value over the samples.
    #[serde(serialize_with = "ser_finite")]
    pub peak: f64,
    /// Its time, s.
    #[serde(serialize_with = "ser_finite")]
    pub time: f64,
    /// The limit (`null`: none given).
    #[serde(serialize_with = "ser_opt_finite")]
    pub limit: Option<f64>,
}

impl Peak {
    fn new(limit: Option<f64>) -> Peak {
        Peak {
            peak: 0.0,
            time: f64::NAN,
            limit,
        }
    }

    fn update(&mut self, v: f64, t: f64) {
        let a = v.abs();
        if a > self.peak || (a.is_nan() && !self.peak.is_nan()) || self.time.is_nan() {
            self.peak = a;
            self.time = t;
        }
    }

    /// Whether the peak is over its limit (a NaN peak always is).
    pub fn violated(&self) -> bool {
        self.limit
            .is_some_and(|l| self.peak > l || self.peak.is_nan())
    }
}

/// One joint's row of the limits table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointRow {
    /// The joint's name.
    pub joint: String,
    /// |q̇|, rad/s.
    pub velocity: Peak,
    /// |q̈|, rad/s².
    pub acceleration: Peak,
    /// |jerk|, rad/s³ (finite difference of q̈, see the module docs).
    pub jerk: Peak,
    /// |τ|, Nm (only when the arm has a torque model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque: Option<Peak>,
}

/// The per-joint table of peaks against the limits (JSON: an array of [`JointRow`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(transparent)]
pub struct LimitsTable {
    /// One row per joint, arm order.
    pub joints: Vec<JointRow>,
}

/// The smallest self-distance over a motion.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SelfDistance {
    /// Distance, m (negative: penetration).
    #[serde(serialize_with = "ser_finite")]
    pub distance: f64,
    /// Its time, s.
    #[serde(serialize_with = "ser_finite")]
    pub time: f64,
    /// The two links.
    pub pair: [String; 2],
}

/// The smallest distance of any link to the obstacle over a motion.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinkClearance {
    /// Distance, m (negative: inside the box).
    #[serde(serialize_with = "ser_finite")]
    pub distance: f64,
    /// Its time, s.
    #[serde(serialize_with = "ser_finite")]
    pub time: f64,
    /// The link.
    pub link: String,
}

/// A violated limit: what, by how much, when.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Violation {
    /// The joint, link or link pair (`a/b`).
    pub subject: String,
    /// `velocity`, `acceleration`, `jerk`, `torque`, `position`, `self-distance` or
    /// `clearance`.
    pub quantity: String,
    /// The measured value (a peak, a distance, a joint angle).
    #[serde(serialize_with = "ser_finite")]
    pub value: f64,
    /// The limit it breaks.
    #[serde(serialize_with = "ser_finite")]
    pub limit: f64,
    /// The unit of both.
    pub unit: String,
    /// When, s.
    #[serde(serialize_with = "ser_finite")]
    pub time: f64,
    /// How badly (see the module docs; > 1).
    #[serde(serialize_with = "ser_finite")]
    pub ratio: f64,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lower = matches!(self.quantity.as_str(), "self-distance" | "clearance");
        let rel = if lower || (self.quantity == "position" && self.value < self.limit) {
            "<"
        } else {
            ">"
        };
        write!(
            f,
            "{} {} {} {} {rel} {} {} at t = {:.3} s",
            self.subject,
            self.quantity,
            sig(self.value),
            self.unit,
            sig(self.limit),
            self.unit,
            self.time
        )
    }
}

/// Three significant digits, at least one decimal for values under 1000.
fn sig(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() {
        format!("{v}")
    } else if a >= 100.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

/// Distances shorter than the margin by this much count as 100 % over (m or rad).
const DISTANCE_SCALE: f64 = 0.01;

/// The limits table of `traj` (arm order) on `arm` under `exec`.
pub fn table(arm: &Arm, exec: &Execution, traj: &Trajectory) -> LimitsTable {
    let n = traj.len();
    let dn = traj.dofs();
    let mut rows: Vec<JointRow> = (0..dn)
        .map(|d| {
            let l = exec.joints.get(d).copied().unwrap_or_default();
            JointRow {
                joint: arm.joint_names().get(d).cloned().unwrap_or_default(),
                velocity: Peak::new(l.velocity),
                acceleration: Peak::new(l.acceleration),
                jerk: Peak::new(l.jerk),
                torque: exec.torques.as_ref().map(|_| Peak::new(l.effort)),
            }
        })
        .collect();
    for k in 0..n {
        let t = traj.t[k];
        let qd = &traj.velocities[k * dn..(k + 1) * dn];
        let qdd = &traj.accelerations[k * dn..(k + 1) * dn];
        let tau = exec
            .torques
            .as_ref()
            .map(|m| m.torques(traj.position(k), qd, qdd));
        for (d, row) in rows.iter_mut().enumerate() {
            row.velocity.update(qd[d], t);
            row.acceleration.update(qdd[d], t);
            if k >= 1 {
                let dt = t - traj.t[k - 1];
                let j = (qdd[d] - traj.accelerations[(k - 1) * dn + d]) / dt;
                row.jerk.update(j, t);
            }
            if let (Some(p), Some(tau)) = (row.torque.as_mut(), &tau) {
                p.update(tau[d], t);
            }
        }
    }
    LimitsTable { joints: rows }
}

/// The smallest self-distance over the motion (`None`: no distance model or no pair).
pub fn self_distance(arm: &Arm, exec: &Execution, traj: &Trajectory) -> Option<SelfDistance> {
    let model = exec.distances.as_ref()?;
    let mut best: Option<SelfDistance> = None;
    for k in 0..traj.len() {
        let Some(PairGap { distance, a, b }) = model.self_distance(arm, traj.position(k)) else {
            continue;
        };
        if best.as_ref().is_none_or(|s| distance < s.distance) {
            best = Some(SelfDistance {
                distance,
                time: traj.t[k],
                pair: [a, b],
            });
        }
    }
    best
}

/// The smallest link-to-box distance over the motion for an obstacle target (`None`: a
/// ball, no distance model or no geometry).
pub fn link_clearance(
    arm: &Arm,
    exec: &Execution,
    target: &Target,
    traj: &Trajectory,
) -> Option<LinkClearance> {
    let model = exec.distances.as_ref()?;
    let Target::Obstacle(o) = target else {
        return None;
    };
    let lo = [o.footprint_min[0], o.footprint_min[1], o.floor];
    let hi = [o.footprint_max[0], o.footprint_max[1], o.height];
    let mut best: Option<LinkClearance> = None;
    for k in 0..traj.len() {
        let Some(LinkGap { distance, link }) = model.box_distance(arm, traj.position(k), lo, hi)
        else {
            continue;
        };
        if best.as_ref().is_none_or(|s| distance < s.distance) {
            best = Some(LinkClearance {
                distance,
                time: traj.t[k],
                link,
            });
        }
    }
    best
}

/// Every violation of a motion: the table's peaks over their limits, the distances under
/// the margin, and the position limit when `limit_margin < 0` (at `position`: the joint,
/// its angle, the limit and the time of the worst sample).
pub fn violations(
    table: &LimitsTable,
    self_distance: Option<&SelfDistance>,
    link_clearance: Option<&LinkClearance>,
    margin: f64,
    position: Option<Violation>,
) -> Vec<Violation> {
    let mut out = Vec::new();
    for row in &table.joints {
        let peaks = [
            ("velocity", "rad/s", Some(&row.velocity)),
            ("acceleration", "rad/s²", Some(&row.acceleration)),
            ("jerk", "rad/s³", Some(&row.jerk)),
            ("torque", "Nm", row.torque.as_ref()),
        ];
        for (quantity, unit, p) in peaks {
            let Some(p) = p.filter(|p| p.violated()) else {
                continue;
            };
            let limit = p.limit.unwrap_or(f64::NAN);
            out.push(Violation {
                subject: row.joint.clone(),
                quantity: quantity.into(),
                value: p.peak,
                limit,
                unit: unit.into(),
                time: p.time,
                ratio: if p.peak.is_nan() {
                    f64::INFINITY
                } else {
                    p.peak / limit
                },
            });
        }
    }
    let short = |d: f64| {
        if d.is_nan() {
            f64::INFINITY
        } else {
            1.0 + (margin - d) / DISTANCE_SCALE
        }
    };
    if let Some(s) = self_distance.filter(|s| s.distance < margin || s.distance.is_nan()) {
        out.push(Violation {
            subject: format!("{}/{}", s.pair[0], s.pair[1]),
            quantity: "self-distance".into(),
            value: s.distance,
            limit: margin,
            unit: "m".into(),
            time: s.time,
            ratio: short(s.distance),
        });
    }
    out.extend(link_clearance.and_then(|c| clearance_violation(c, margin)));
    out.extend(position);
    out
}

/// The link clearance's violation when it is under `margin` (or NaN), ratio as a
/// distance's (see the module docs).
pub fn clearance_violation(c: &LinkClearance, margin: f64) -> Option<Violation> {
    (c.distance < margin || c.distance.is_nan()).then(|| Violation {
        subject: c.link.clone(),
        quantity: "clearance".into(),
        value: c.distance,
        limit: margin,
        unit: "m".into(),
        time: c.time,
        ratio: if c.distance.is_nan() {
            f64::INFINITY
        } else {
            1.0 + (margin - c.distance) / DISTANCE_SCALE
        },
    })
}

/// The distance every moving link keeps from `target`'s box: the larger of the
/// obstacle's own margin and the collision margin (`margin`); `margin` for a ball.
pub fn clearance_margin(target: &Target, margin: f64) -> f64 {
    match target {
        Target::Obstacle(o) => o.margin.max(margin),
        Target::Ball(_) => margin,
    }
}

/// The worst violation of `all` by ratio (`None`: none).
pub fn binding(all: Vec<Violation>) -> Option<Violation> {
    all.into_iter().max_by(|a, b| a.ratio.total_cmp(&b.ratio))
}

/// The position-limit violation of `traj` on `arm`: the joint and sample of the smallest
/// margin, when it is negative.
pub fn position_violation(arm: &Arm, traj: &Trajectory) -> Option<Violation> {
    let mut worst: Option<(f64, usize, usize)> = None;
    let dn = traj.dofs();
    for k in 0..traj.len() {
        let q = traj.position(k);
        for (d, &(lo, hi)) in arm.limits().iter().enumerate().take(dn) {
            let m = (q[d] - lo).min(hi - q[d]);
            if worst.is_none_or(|(w, _, _)| m < w || (m.is_nan() && !w.is_nan())) {
                worst = Some((m, k, d));
            }
        }
    }
    let (m, k, d) = worst?;
    if m >= 0.0 {
        return None;
    }
    let q = traj.position(k)[d];
    let (lo, hi) = arm.limits()[d];
    let limit = if q < lo { lo } else { hi };
    Some(Violation {
        subject: arm.joint_names()[d].clone(),
        quantity: "position".into(),
        value: q,
        limit,
        unit: "rad".into(),
        time: traj.t[k],
        ratio: if m.is_nan() {
            f64::INFINITY
        } else {
            1.0 + (-m) / DISTANCE_SCALE
        },
    })
}

/// The execution measures of a motion (this module's; all `None` and feasible without an
/// execution).
pub(super) struct Executable {
    pub(super) table: Option<LimitsTable>,
    pub(super) self_distance: Option<SelfDistance>,
    pub(super) link_clearance: Option<LinkClearance>,
    pub(super) binding: Option<Violation>,
    pub(super) feasible: bool,
}

impl Executable {
    pub(super) fn of(
        motion: Option<&Motion>,
        arm: &Arm,
        target: &Target,
        limit_margin: f64,
        diverged: bool,
    ) -> Executable {
        let none = Executable {
            table: None,
            self_distance: None,
            link_clearance: None,
            binding: None,
            feasible: true,
        };
        let (Some(exec), Some(m)) = (arm.execution(), motion) else {
            return none;
        };
        let tr = &m.trajectory;
        let table = table(arm, exec, tr);
        let self_distance = self_distance(arm, exec, tr);
        let link_clearance = link_clearance(arm, exec, target, tr);
        let position = (limit_margin < 0.0 || limit_margin.is_nan())
            .then(|| position_violation(arm, tr))
            .flatten();
        let mut all = violations(&table, self_distance.as_ref(), None, exec.margin, position);
        // Every moving link keeps the obstacle's margin too, not only the forearm.
        let cm = clearance_margin(target, exec.margin);
        all.extend(
            link_clearance
                .as_ref()
                .and_then(|c| clearance_violation(c, cm)),
        );
        let feasible = !diverged && all.iter().all(|v| v.quantity == "position");
        Executable {
            binding: binding(all),
            table: Some(table),
            self_distance,
            link_clearance,
            feasible,
        }
    }
}
