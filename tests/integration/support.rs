//! What the integration tests share: the compiled-in models (expanded once for the whole test
//! binary), the repository root, the `mm` binary and scratch directories.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mm_macros::robot_model!("robots/rtr_2_0.urdf");
mm_macros::robot_model!("robots/tiago_no_hand.urdf", name = Tiago);
// rtr_2_0 with every friction and actuator term (tanh Coulomb, v_s = 0.05).
mm_macros::robot_model!("robots/rtr_2_0_friction.json", name = RtrFriction);
mm_macros::robot_model!("robots/omni_3_0.json", name = Omni30);
mm_macros::robot_model!("robots/mecanum_4_0.json", name = Mecanum40);

/// The repository root (the root package's directory).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `mm` binary as a command, run in the repository root.
pub fn mm_command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mm"));
    c.current_dir(root());
    c
}

/// Runs `mm` with `args` in the repository root.
pub fn mm(args: &[&str]) -> Output {
    mm_command()
        .args(args)
        .output()
        .expect("the mm binary runs")
}

/// `mm animate` of a run's CSV log into `gif` (1 s at 5 frames per second, 200 pixels wide):
/// asserts that it succeeds with 5 frames and writes a GIF, and returns the file's bytes.
pub fn animate_gif(run_csv: &str, gif: &Path) -> Vec<u8> {
    let out = mm(&[
        "animate",
        run_csv,
        "-o",
        gif.to_str().expect("a UTF-8 path"),
        "--seconds",
        "1",
        "--fps",
        "5",
        "--size",
        "200",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("(5 frames)"));
    let bytes = std::fs::read(gif).expect("the GIF was written");
    assert_eq!(&bytes[..6], b"GIF89a");
    bytes
}

/// An empty scratch directory for one test, under cargo's temporary directory for tests.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a scratch directory");
    d
}

/// The adaptive law of Theorem 1 on `model` through the controller registry, with the given
/// kinematic gains, dynamic gains and a_hat(0) (in the gains' parameter set), no robust options
/// and no actuator limits.
pub fn adaptive<'a, M, T, A>(
    model: &'a M,
    platform: &'a T,
    arm: &'a A,
    llt: mm_runtime::kinematic::LltGains,
    gains: &'a mm_runtime::control::DynamicGains,
    a_hat0: &'a [f64],
) -> Result<Box<dyn mm_runtime::controller::Controller + 'a>, mm_runtime::fault::Fault>
where
    M: mm_runtime::RobotModel,
    T: mm_runtime::trajectory::PlatformTrajectory,
    A: mm_runtime::trajectory::ArmTrajectory,
{
    static NO_ROBUST: std::sync::OnceLock<mm_runtime::control::Robust> = std::sync::OnceLock::new();
    let spec = mm_runtime::controller::ControllerSpec {
        algorithm: mm_runtime::controller::Algorithm::Adaptive,
        llt,
        gains,
        robust: NO_ROBUST.get_or_init(Default::default),
        a_true: a_hat0,
        a_true_set: a_hat0,
        a_hat0,
        limits: mm_runtime::controller::Limits::none(),
    };
    mm_runtime::controller::Algorithm::Adaptive.build(model, platform, arm, spec)
}

/// The system allocator, counting each thread's allocations and its live and peak heap bytes
/// (the test harness runs tests on parallel threads; thread-local counts see only the test's
/// own work).
struct Counting;

thread_local! {
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    static LIVE: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
    static PEAK: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
}

fn grow(bytes: isize) {
    let _ = LIVE.try_with(|l| {
        let v = l.get() + bytes;
        l.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        grow(layout.size() as isize);
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        grow(-(layout.size() as isize));
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        grow(new_size as isize - layout.size() as isize);
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations (and reallocations) made by this thread so far.
pub fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

/// The most heap bytes this thread held at once while `f` ran, above what it held before.
pub fn peak_heap_growth<R>(f: impl FnOnce() -> R) -> (R, isize) {
    let start = LIVE.with(|l| l.get());
    PEAK.with(|p| p.set(start));
    let r = f();
    (r, PEAK.with(|p| p.get()) - start)
}

/// A one-run scenario file `dir/scenario.toml` of the adaptive law on rtr_2_0 (the paper's
/// circle, gains and initial state; sampled at 1 kHz, RK4 at 1 ms, outputs in `dir/out`): `arm`
/// is the body of its `[arm]` table, `extra` tables are appended. Without the description's
/// limits, as `scenarios/circle.toml` (with them, the designed excitation's playback exceeds
/// theta3's 3 rad/s velocity limit at t = 0.014 s).
pub fn rtr_scenario(dir: &Path, arm: &str, t_end: f64, log_interval: f64, extra: &str) -> PathBuf {
    let robot = root().join("robots/rtr_2_0.urdf");
    let text = format!(
        r#"robot = {robot:?}
output = {out:?}

[[runs]]
name = "adaptive"
algorithm = "adaptive"

[trajectory]
kind = "circle"
radius = 10.0
rate = 1.0

[arm]
{arm}

[initial]
root_pose = [-0.8, -10.4, -0.3]
arm = [1.0707963267948966, 0.7, 2.0707963267948966]
eta = [5.5, 4.5]

[dynamic]
lambda = 2.0
k0_wheels = 300.0
k0_arm = 20.0
gamma = 1.0
params = "base"
guess_factor = 0.6

[simulation]
limits = false
timing = "sampled"
control_rate = 1000.0
t_end = {t_end:?}
integrator = "rk4"
dt = 1e-3
log_interval = {log_interval:?}

{extra}
"#,
        robot = robot.display().to_string(),
        out = dir.join("out").display().to_string()
    );
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The rows of `mm simulate`'s summary table: each run's name and its numbers (t_end, |e_x|,
/// |e_y|, |e_theta|, max|e_arm|, max|u|; a fixed base: t_end, max|e_arm|, max|u|).
pub fn summary_rows(out: &str) -> Vec<(String, Vec<f64>)> {
    out.lines()
        .skip_while(|l| !l.starts_with("run "))
        .skip(1)
        .take_while(|l| !l.starts_with("outputs in"))
        .map(|l| {
            let mut w = l.split_whitespace();
            let name = w.next().unwrap().to_string();
            (name, w.map(|x| x.parse().unwrap()).collect())
        })
        .collect()
}
