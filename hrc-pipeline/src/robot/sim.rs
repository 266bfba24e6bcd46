//! The simulated UR16e on a mobile base: trapezoidal tool motion within the tool speed and
//! acceleration limits and the base, shoulder and elbow joint speed limits, reach, payload.

use serde::Serialize;

use super::{Robot, RobotCommand, RobotState};
use crate::error::{Error, Result};

/// Limits of the simulated UR16e on its base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimRobotLimits {
    /// Tool speed, m/s (the UR16e's collaborative default TCP limit is 1.0 m/s; ISO/TS 15066
    /// practice near people is lower).
    pub tool_speed_mps: f64,
    /// Tool acceleration, m/s^2.
    pub tool_accel_mps2: f64,
    /// Reach from the base, metres (UR16e: 0.9).
    pub reach_m: f64,
    /// Base speed, m/s.
    pub base_speed_mps: f64,
    /// Payload, kg (UR16e: 16).
    pub payload_kg: f64,
    /// Gripper closing or opening, seconds.
    pub gripper_s: f64,
    /// Grip correction, seconds.
    pub correct_grip_s: f64,
    /// Handing over to the human (`ExecuteHumanActions`), seconds.
    pub human_handover_s: f64,
    /// Height of the arm's mount on the base, metres.
    pub mount_height_m: f64,
    /// Where the base stands relative to the tool's home, metres (x, y).
    pub base_offset_m: [f64; 2],
    /// Base and shoulder joint speed, rad/s (UR16e: 120 deg/s).
    pub shoulder_joint_speed_radps: f64,
    /// Elbow joint speed, rad/s (UR16e: 180 deg/s).
    pub elbow_joint_speed_radps: f64,
}

impl SimRobotLimits {
    /// Checks every limit; errors are named `robot.limits.NAME`.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, message: String| {
            Err(Error::Config {
                name: format!("robot.limits.{name}"),
                message,
            })
        };
        for (name, v) in [
            ("tool_speed_mps", self.tool_speed_mps),
            ("tool_accel_mps2", self.tool_accel_mps2),
            ("reach_m", self.reach_m),
            ("base_speed_mps", self.base_speed_mps),
            ("payload_kg", self.payload_kg),
            (
                "shoulder_joint_speed_radps",
                self.shoulder_joint_speed_radps,
            ),
            ("elbow_joint_speed_radps", self.elbow_joint_speed_radps),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, format!("{v}: must be finite and > 0"));
            }
        }
        for (name, v) in [
            ("gripper_s", self.gripper_s),
            ("correct_grip_s", self.correct_grip_s),
            ("human_handover_s", self.human_handover_s),
            ("mount_height_m", self.mount_height_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, format!("{v}: must be finite and >= 0"));
            }
        }
        if !self.base_offset_m.iter().all(|v| v.is_finite()) {
            return bad(
                "base_offset_m",
                format!("{:?}: must be finite", self.base_offset_m),
            );
        }
        Ok(())
    }
}

/// UR16e: shoulder above the mount, metres (DH `d1`).
pub const UR16E_SHOULDER_HEIGHT_M: f64 = 0.1807;
/// UR16e: upper arm, metres (DH `a2`).
pub const UR16E_UPPER_ARM_M: f64 = 0.4784;
/// UR16e: forearm, metres (DH `a3`).
pub const UR16E_FOREARM_M: f64 = 0.36;

impl Default for SimRobotLimits {
    fn default() -> Self {
        Self {
            tool_speed_mps: 0.5,
            tool_accel_mps2: 1.5,
            reach_m: 0.9,
            base_speed_mps: 0.6,
            payload_kg: 16.0,
            gripper_s: 0.6,
            correct_grip_s: 0.4,
            human_handover_s: 2.0,
            mount_height_m: 0.5,
            base_offset_m: [-0.45, 0.0],
            shoulder_joint_speed_radps: 120f64.to_radians(),
            elbow_joint_speed_radps: 180f64.to_radians(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Motion {
    name: String,
    start_s: f64,
    from_m: [f64; 3],
    to_m: [f64; 3],
    /// Duration of the tool move (trapezoidal profile), seconds.
    move_s: f64,
    /// Extra time after the move (base travel, gripper), seconds.
    dwell_s: f64,
    fail: bool,
}

/// The simulated arm and base: the tool moves on straight lines with a trapezoidal speed
/// profile within the tool speed and acceleration limits, slowed down when the base, shoulder
/// or elbow joint (a two-link model of the UR16e) would exceed its speed limit; a target
/// beyond the arm's reach first drives the base (at its speed) until it is in reach; grasping
/// a parcel above the payload fails (`GraspParcel:failed`).
#[derive(Debug, Clone)]
pub struct SimRobot {
    limits: SimRobotLimits,
    base_m: [f64; 3],
    tool_m: [f64; 3],
    motion: Option<Motion>,
    feedback: Option<String>,
    stopped: bool,
    now_s: f64,
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl SimRobot {
    /// A robot with its tool at `home_m`, the base at `home_m + limits.base_offset_m`.
    pub fn new(home_m: [f64; 3], limits: SimRobotLimits) -> Result<Self> {
        limits.validate()?;
        if !home_m.iter().all(|v| v.is_finite()) {
            return Err(Error::Config {
                name: "robot.home_m".into(),
                message: format!("{home_m:?}: must be finite"),
            });
        }
        Ok(Self {
            limits,
            base_m: [
                home_m[0] + limits.base_offset_m[0],
                home_m[1] + limits.base_offset_m[1],
                0.0,
            ],
            tool_m: home_m,
            motion: None,
            feedback: None,
            stopped: false,
            now_s: 0.0,
        })
    }

    /// Time of a straight move of `d` metres with the trapezoidal profile.
    fn move_time_s(&self, d: f64) -> f64 {
        let (v, a) = (self.limits.tool_speed_mps, self.limits.tool_accel_mps2);
        let ramp = v * v / a;
        if d >= ramp {
            d / v + v / a
        } else {
            2.0 * (d / a).sqrt()
        }
    }

    /// Base yaw, shoulder and elbow angles of the arm reaching `p` from the base at `base`
    /// (a planar two-link model of the UR16e's first three joints; targets out of reach
    /// are clamped to the reachable shell).
    fn joints(&self, base: [f64; 3], p: [f64; 3]) -> [f64; 3] {
        let (l1, l2) = (UR16E_UPPER_ARM_M, UR16E_FOREARM_M);
        let (dx, dy) = (p[0] - base[0], p[1] - base[1]);
        let r = (dx * dx + dy * dy).sqrt();
        let z = p[2] - self.limits.mount_height_m - UR16E_SHOULDER_HEIGHT_M;
        let d = (r * r + z * z)
            .sqrt()
            .clamp((l1 - l2).abs() + 1e-6, l1 + l2 - 1e-6);
        let elbow = std::f64::consts::PI
            - ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2))
                .clamp(-1.0, 1.0)
                .acos();
        let shoulder = z.atan2(r)
            + ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d))
                .clamp(-1.0, 1.0)
                .acos();
        [dy.atan2(dx), shoulder, elbow]
    }

    /// The slowest joint's time for a move from `from` to `to`, seconds.
    fn joint_time_s(&self, from: [f64; 3], to: [f64; 3]) -> f64 {
        let ([b0, s0, e0], [b1, s1, e1]) =
            (self.joints(self.base_m, from), self.joints(self.base_m, to));
        let turn = (b1 - b0 + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        let (ws, we) = (
            self.limits.shoulder_joint_speed_radps,
            self.limits.elbow_joint_speed_radps,
        );
        (turn.abs() / ws)
            .max((s1 - s0).abs() / ws)
            .max((e1 - e0).abs() / we)
    }

    /// Distance covered after `t` seconds of a move of `d` metres.
    fn covered_m(&self, d: f64, t: f64) -> f64 {
        let (v, a) = (self.limits.tool_speed_mps, self.limits.tool_accel_mps2);
        let total = self.move_time_s(d);
        if t >= total {
            return d;
        }
        let t_acc = if d >= v * v / a { v / a } else { total / 2.0 };
        let v_peak = a * t_acc;
        if t <= t_acc {
            0.5 * a * t * t
        } else if t <= total - t_acc {
            0.5 * a * t_acc * t_acc + v_peak * (t - t_acc)
        } else {
            let rest = total - t;
            d - 0.5 * a * rest * rest
        }
    }

    fn tool_at(&self, m: &Motion, now_s: f64) -> [f64; 3] {
        let d = dist(m.from_m, m.to_m);
        if d <= 0.0 || m.move_s <= 0.0 {
            return m.to_m;
        }
        // A joint-limited move follows the same profile, slowed down.
        let slow = self.move_time_s(d) / m.move_s;
        let u = (self.covered_m(d, (now_s - m.start_s).max(0.0) * slow) / d).clamp(0.0, 1.0);
        let ([a, b, c], [x, y, z]) = (m.from_m, m.to_m);
        [a + (x - a) * u, b + (y - b) * u, c + (z - c) * u]
    }

    /// The tool position now.
    pub fn tool_m(&self) -> [f64; 3] {
        self.tool_m
    }
}

impl Robot for SimRobot {
    fn name(&self) -> String {
        "simulated UR16e".into()
    }

    fn command(&mut self, command: &RobotCommand, now_s: f64) -> Result<()> {
        self.update(now_s)?;
        match command {
            RobotCommand::Stop => {
                self.motion = None;
                self.stopped = true;
            }
            RobotCommand::Step {
                name,
                target_m,
                parcel_weight_kg,
            } => {
                let l = self.limits;
                let from = self.tool_m;
                let (to, dwell, fail) = match name.as_str() {
                    "MoveArmToGrasp" => ([from[0], from[1], (from[2] - 0.2).max(0.05)], 0.0, false),
                    "LiftParcel" => ([from[0], from[1], from[2] + 0.3], 0.0, false),
                    "CorrectGrip" => (from, l.correct_grip_s, false),
                    "GraspParcel" => (
                        from,
                        l.gripper_s,
                        parcel_weight_kg.is_some_and(|w| {
                            !matches!(
                                w.partial_cmp(&l.payload_kg),
                                Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
                            )
                        }),
                    ),
                    "ReleaseParcel" => (from, l.gripper_s, false),
                    "ExecuteHumanActions" => (from, l.human_handover_s, false),
                    _ => (target_m.unwrap_or(from), 0.0, false),
                };
                if !to.iter().all(|v| v.is_finite()) {
                    return Err(Error::Robot(format!("{name}: target {to:?} is not finite")));
                }
                // Out of reach: the base drives first.
                let horizontal =
                    ((to[0] - self.base_m[0]).powi(2) + (to[1] - self.base_m[1]).powi(2)).sqrt();
                let drive_m = (horizontal - l.reach_m).max(0.0);
                if drive_m > 0.0 && horizontal > 0.0 {
                    let k = drive_m / horizontal;
                    self.base_m[0] += (to[0] - self.base_m[0]) * k;
                    self.base_m[1] += (to[1] - self.base_m[1]) * k;
                }
                self.motion = Some(Motion {
                    name: name.clone(),
                    start_s: now_s,
                    from_m: from,
                    to_m: to,
                    move_s: self
                        .move_time_s(dist(from, to))
                        .max(self.joint_time_s(from, to)),
                    dwell_s: dwell + drive_m / l.base_speed_mps,
                    fail,
                });
                self.stopped = false;
                self.feedback = None;
            }
        }
        Ok(())
    }

    fn update(&mut self, now_s: f64) -> Result<RobotState> {
        if !now_s.is_finite() {
            return Err(Error::Robot(format!("time {now_s} is not finite")));
        }
        self.now_s = self.now_s.max(now_s);
        if let Some(m) = self.motion.clone() {
            self.tool_m = self.tool_at(&m, self.now_s);
            if self.now_s >= m.start_s + m.move_s + m.dwell_s {
                self.tool_m = m.to_m;
                self.feedback = Some(format!(
                    "{}:{}",
                    m.name,
                    if m.fail { "failed" } else { "done" }
                ));
                self.motion = None;
            }
        }
        Ok(RobotState {
            tool_m: self.tool_m,
            running: self.motion.as_ref().map(|m| m.name.clone()),
            feedback: self.feedback.clone(),
            stopped: self.stopped,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn moves_with_the_trapezoidal_profile_and_reports_done() {
        // The base 0.5 m to the side: the joints stay within their limits on this move.
        let limits = SimRobotLimits {
            base_offset_m: [0.0, -0.5],
            ..SimRobotLimits::default()
        };
        let mut r = SimRobot::new([0.0, 0.0, 1.0], limits).unwrap();
        let cmd = RobotCommand::Step {
            name: "MoveToParcel".into(),
            target_m: Some([0.5, 0.0, 1.0]),
            parcel_weight_kg: None,
        };
        r.command(&cmd, 0.0).unwrap();
        // 0.5 m at 0.5 m/s with 1.5 m/s^2: 0.5 / 0.5 + 0.5 / 1.5 = 1.333 s.
        let s = r.update(1.0).unwrap();
        assert_eq!(s.running.as_deref(), Some("MoveToParcel"));
        assert!(s.tool_m[0] > 0.3 && s.tool_m[0] < 0.5);
        let s = r.update(1.34).unwrap();
        assert_eq!(s.feedback.as_deref(), Some("MoveToParcel:done"));
        assert_eq!(s.tool_m, [0.5, 0.0, 1.0]);
    }

    #[test]
    fn heavy_parcel_fails_the_grasp_and_stop_stops() {
        let mut r = SimRobot::new([0.0, 0.0, 1.0], SimRobotLimits::default()).unwrap();
        let grasp = RobotCommand::Step {
            name: "GraspParcel".into(),
            target_m: None,
            parcel_weight_kg: Some(18.0),
        };
        r.command(&grasp, 0.0).unwrap();
        assert_eq!(
            r.update(0.7).unwrap().feedback.as_deref(),
            Some("GraspParcel:failed")
        );
        let mv = RobotCommand::Step {
            name: "MoveToContainer".into(),
            target_m: Some([0.0, 0.5, 1.0]),
            parcel_weight_kg: None,
        };
        r.command(&mv, 1.0).unwrap();
        r.command(&RobotCommand::Stop, 1.2).unwrap();
        let s = r.update(5.0).unwrap();
        assert!(s.stopped && s.running.is_none() && s.feedback.is_none());
        assert!(s.tool_m[1] > 0.0 && s.tool_m[1] < 0.5);
    }

    #[test]
    fn joint_speed_limits_slow_down_a_turn_about_the_base() {
        // The base at the origin, the tool 0.6 m in front of it.
        let at_origin = |tool_speed_mps: f64, tool_accel_mps2: f64| SimRobotLimits {
            base_offset_m: [-0.6, 0.0],
            tool_speed_mps,
            tool_accel_mps2,
            ..SimRobotLimits::default()
        };
        let half_turn = RobotCommand::Step {
            name: "MoveToParcel".into(),
            target_m: Some([-0.6, 0.001, 1.0]),
            parcel_weight_kg: None,
        };
        // At 0.5 m/s the 1.2 m line takes 1.2 / 0.5 + 0.5 / 1.5 = 2.73 s, longer than the
        // base joint's half turn at 120 deg/s (1.5 s): the line sets the time.
        let mut r = SimRobot::new([0.6, 0.0, 1.0], at_origin(0.5, 1.5)).unwrap();
        r.command(&half_turn, 0.0).unwrap();
        assert!(r.update(2.72).unwrap().running.is_some());
        assert!(r.update(2.74).unwrap().feedback.is_some());
        // A 5 m/s tool would take 0.34 s; the base joint's 1.5 s sets the time.
        let mut r = SimRobot::new([0.6, 0.0, 1.0], at_origin(5.0, 50.0)).unwrap();
        r.command(&half_turn, 0.0).unwrap();
        assert!(r.update(1.49).unwrap().running.is_some());
        assert!(r.update(1.51).unwrap().feedback.is_some());
    }

    #[test]
    fn out_of_reach_drives_the_base_first() {
        // Fast joints, the base under the tool: only the drive and the line count.
        let limits = SimRobotLimits {
            base_offset_m: [0.0, 0.0],
            shoulder_joint_speed_radps: 100.0,
            elbow_joint_speed_radps: 100.0,
            ..SimRobotLimits::default()
        };
        let mut r = SimRobot::new([0.0, 0.0, 1.0], limits).unwrap();
        let cmd = RobotCommand::Step {
            name: "MoveToParcel".into(),
            target_m: Some([2.0, 0.0, 0.5]),
            parcel_weight_kg: None,
        };
        r.command(&cmd, 0.0).unwrap();
        // 1.1 m of base travel at 0.6 m/s adds 1.83 s to the tool move.
        let move_s = r.move_time_s(dist([0.0, 0.0, 1.0], [2.0, 0.0, 0.5]));
        assert!(r.update(move_s + 1.8).unwrap().running.is_some());
        assert!(r.update(move_s + 1.84).unwrap().feedback.is_some());
    }
}
