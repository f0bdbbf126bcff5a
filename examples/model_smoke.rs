//! Prints the rtr_2_0 model at one state (a smoke test of `robot_model!`).
use mm_runtime::nalgebra::SVector;
use mm_runtime::RobotModel;

mm_macros::robot_model!("robots/rtr_2_0.urdf");

fn main() {
    let q = SVector::<f64, 8>::from_column_slice(&[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]);
    let a = SVector::<f64, 60>::from_column_slice(&Rtr20::PARAM_VALUES);
    println!("Q* = {}", Rtr20::q_star(&q, &a));
    println!("{} has {:?}", Rtr20.name(), Rtr20.dims());
}
