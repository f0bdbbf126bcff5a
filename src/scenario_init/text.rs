//! The initial scenario written as TOML, with its header and the joints named in comments.

use super::*;
use mm_runtime::{PlatformKind, RobotModel};

/// The scenario's TOML text for `model`, whose description is at `robot` relative to the
/// scenario file; `command` goes into the header.
pub fn scenario_text<M: RobotModel>(
    model: &M,
    robot: &str,
    opts: &InitOptions,
    command: &str,
) -> crate::Result<String> {
    opts.validate()?;
    let g = model.platform();
    let lay = model.dims().layout;
    let mobile = g.kind != PlatformKind::Fixed;
    if !mobile && lay.arm == 0 {
        return Err("a fixed base without arm joints has nothing to control".into());
    }
    if !mobile && opts.any_path_option() {
        return Err("the robot's base is fixed, so it has no platform path (--trajectory, --radius, --rate and --speed are for a mobile base)".into());
    }
    let arm = arm_plan(model);
    let platform = if mobile {
        Some(platform_plan(model, opts)?)
    } else {
        None
    };
    let efforts = crate::scenario::gives_effort_limits(model);
    let mut t = header(model, robot, command, mobile);
    let _ = writeln!(t, "robot = {}", toml_string(robot));
    t.push_str("# Outputs go to target/<this file's name> in the directory mm runs in, unless\n# output = \"...\" (relative to this file) says where.\n");
    t.push_str("algorithms = [\"adaptive\", \"kinematic\"]\n\n");
    if let Some(p) = &platform {
        write_platform(&mut t, opts, p);
    }
    write_arm(&mut t, &arm, platform.as_ref());
    if mobile {
        let text = if g.kind == PlatformKind::Differential {
            "[kinematic]\n\
             # The Lee-Lee-Teng law: k0 on the error along the heading, k1 on the heading error (1/s);\n\
             # the lateral error decays at about eps v_d per second (eps < 0.5).\n\
             k0 = 1.0\nk1 = 1.0\neps = 0.4\n\n"
        } else {
            "[kinematic]\n\
             # The holonomic law: the position and heading errors decay as exp(-k0 t), exp(-k1 t).\n\
             k0 = 1.0\nk1 = 1.0\n\n"
        };
        t.push_str(text);
    }
    t.push_str(
        "[dynamic]\n\
         lambda = 2.0\n\
         # K(0), a bound on K and Gamma per entry from the model at the initial posture and the\n\
         # control rate (docs/controller.md, \"Gains from the model\"); k0_wheels, k0_arm or gamma\n\
         # here replace the rule's.\n\
         gains = \"model\"\n\
         # a_hat within +- 100 % of the description's base parameters.\n\
         projection = 1.0\n\
         params = \"base\"\n\
         # a_hat(0) = 0.6 a: the law starts from estimates 40 % below the description's.\n\
         guess_factor = 0.6\n\n",
    );
    let _ = write!(
        t,
        "[simulation]\n\
         # Sampled-data control at 1 kHz, the plant integrated by RK4 in steps of the sample\n\
         # period with the command held.\n\
         timing = \"sampled\"\n\
         control_rate = 1000.0\n\
         integrator = \"rk4\"\n\
         dt = 1e-3\n\
         t_end = {}\n\
         log_interval = 0.02\n",
        num(opts.t_end.unwrap_or(DEFAULT_T_END))
    );
    if efforts {
        t.push_str("# The description gives effort limits: torques clipped to them (adaptation frozen while\n# clipped), positions and rates outside the joints' limits are faults.\nlimits = true\n");
    } else {
        t.push_str("# The description gives no effort limits.\nlimits = false\n");
    }
    Ok(t)
}

/// The file's header: how it was made, the robot, and what to change.
pub(super) fn header<M: RobotModel>(model: &M, robot: &str, command: &str, mobile: bool) -> String {
    let g = model.platform();
    let lay = model.dims().layout;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# A scenario for {} ({robot}), written by\n#   {command}\n# and runnable as written: `mm simulate <this file>`.",
        model.name()
    );
    if mobile {
        let _ = writeln!(
            t,
            "# The robot: a {} platform (wheel radius {} m, track {} m, {} wheel rates in eta) and\n# {} arm joints.",
            g.kind.name(),
            num(g.radius),
            num(g.track),
            lay.wheels,
            lay.arm
        );
    } else {
        let _ = writeln!(
            t,
            "# The robot: {} arm joints on a fixed base (no platform trajectory).",
            lay.arm
        );
    }
    t.push_str(if mobile {
        "# What to change: the desired motion ([trajectory], [arm]), the initial offset ([initial];\n\
         # keep eta the wheel rates of the path's initial velocity), t_end, and the runs\n"
    } else {
        "# What to change: the arm's motion ([arm]), its initial posture ([initial]), t_end, and\n\
         # the runs\n"
    });
    t.push_str(
        "# (`algorithms`: adaptive, adaptive_explicit, exact_linearization, slotine_li_known,\n\
         # kinematic). The gains are scaled to the robot by the model (gains = \"model\").\n",
    );
    t
}

pub(super) fn write_platform(t: &mut String, opts: &InitOptions, p: &PlatformPlan) {
    let _ = writeln!(t, "[trajectory]\n# {}", wrap_comment(&p.comment));
    let _ = writeln!(t, "kind = \"{}\"", opts.kind().name());
    for (k, v) in &p.keys {
        let _ = writeln!(t, "{k} = {v}");
    }
    t.push('\n');
}

pub(super) fn write_arm(t: &mut String, arm: &ArmPlan, platform: Option<&PlatformPlan>) {
    let names = arm.names.join(", ");
    t.push_str("[arm]\n");
    match &arm.sine {
        None => {
            t.push_str("# Each joint at 0 moved into the middle 80 % of its range, held.\n");
            let _ = writeln!(t, "kind = \"constant\"\n# {}", wrap_comment(&names));
            let _ = writeln!(t, "position = {}", array(&arm.posture));
        }
        Some((amplitude, rate)) => {
            t.push_str("# q_i = centre_i + amplitude_i sin(rate_i t): each centre 0, moved in so that the sine stays\n# in the middle 80 % of the joint's range; the peak rates within 30 % of the velocity limits.\n");
            let _ = writeln!(t, "kind = \"sine\"\n# {}", wrap_comment(&names));
            let _ = writeln!(t, "centre = {}", array(&arm.posture));
            let _ = writeln!(t, "amplitude = {}", array(amplitude));
            let _ = writeln!(t, "rate = {}", array(rate));
        }
    }
    t.push_str("\n[initial]\n");
    if let Some(p) = platform {
        let _ = writeln!(
            t,
            "# The tracked point {} m behind and {} m right of the path's start, turned {HEADING_OFFSET} rad away.\n# x, y, theta\nroot_pose = {}",
            num(p.offset),
            num(p.offset),
            array(&p.root_pose)
        );
    }
    let _ = writeln!(
        t,
        "# Off the posture by 0.1 rad (0.02 m) or less, the way gravity pulls each loaded joint: within\n# the limits, lambda times the offset within 30 % of each velocity limit.\n# {}\narm = {}",
        wrap_comment(&names),
        array(&arm.initial)
    );
    if let Some(p) = platform {
        let _ = writeln!(
            t,
            "# The wheel rates of the path's initial velocity.\n# {}\neta = {}",
            p.eta_names.join(", "),
            array(&p.eta)
        );
    }
    t.push('\n');
}

/// A comment's text wrapped at about 95 columns, continued with `# `.
pub(super) fn wrap_comment(s: &str) -> String {
    let mut out = String::new();
    let mut line = 0;
    for w in s.split_whitespace() {
        if line > 0 && line + 1 + w.len() > 94 {
            out.push_str("\n# ");
            line = 0;
        } else if line > 0 {
            out.push(' ');
            line += 1;
        }
        out.push_str(w);
        line += w.len();
    }
    out
}

/// A TOML basic string.
pub(super) fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
