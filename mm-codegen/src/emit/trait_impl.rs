//! The `RobotModel` implementation of the emitted type: the slice-based trait over its
//! fixed-size functions.

/// The `impl RobotModel for <type>` block.
/// `layout` is the (pose, wheels, arm) split of q as the runtime's `Layout` literal.
#[allow(clippy::too_many_arguments)]
pub(super) fn trait_impl(
    (n, nz, nu): (usize, usize, usize),
    layout: &str,
    p: usize,
    pb: usize,
    ty: &str,
    rt: &str,
) -> String {
    format!(
        r#"
impl {rt}::RobotModel for {ty} {{
    fn name(&self) -> &str {{ Self::NAME }}
    fn dims(&self) -> {rt}::Dims {{ {rt}::Dims {{ n: {n}, nz: {nz}, nu: {nu}, p: {p}, p_base: {pb}, layout: {layout} }} }}
    fn q_names(&self) -> &[&str] {{ &Self::Q_NAMES }}
    fn z_names(&self) -> &[&str] {{ &Self::Z_NAMES }}
    fn u_names(&self) -> &[&str] {{ &Self::U_NAMES }}
    fn q_units(&self) -> &[&str] {{ &Self::Q_UNITS }}
    fn param_names(&self, set: {rt}::ParamSet) -> &[&str] {{
        match set {{ {rt}::ParamSet::Standard => &Self::PARAM_NAMES, {rt}::ParamSet::Base => &Self::BASE_PARAM_NAMES }}
    }}
    fn param_values(&self, set: {rt}::ParamSet) -> &[f64] {{
        match set {{ {rt}::ParamSet::Standard => &Self::PARAM_VALUES, {rt}::ParamSet::Base => &Self::BASE_PARAM_VALUES }}
    }}
    fn base_map(&self) -> &[f64] {{ &Self::BASE_MAP }}
    fn effort_limits(&self) -> &[f64] {{ &Self::EFFORT_LIMITS }}
    fn velocity_limits(&self) -> &[f64] {{ &Self::VELOCITY_LIMITS }}
    fn position_limits(&self) -> &[[f64; 2]] {{ &Self::POSITION_LIMITS }}
    fn actuator_params(&self) -> &[{rt}::ActuatorParam] {{ &Self::ACTUATOR_PARAMS }}
    fn platform(&self) -> {rt}::PlatformGeometry {{
        Self::PLATFORM
    }}
    fn gbar(&self, q: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {gn}];
        Self::gbar_into({rt}::fixed(q), &mut o);
        out[..{gn}].copy_from_slice(&o);
    }}
    fn q_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nn}];
        Self::q_star_into({rt}::fixed(q), {rt}::fixed(a), &mut o);
        out[..{nn}].copy_from_slice(&o);
    }}
    fn c_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nn}];
        Self::c_star_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(a), &mut o);
        out[..{nn}].copy_from_slice(&o);
    }}
    fn d_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nz}];
        Self::d_star_into({rt}::fixed(q), {rt}::fixed(a), &mut o);
        out[..{nz}].copy_from_slice(&o);
    }}
    fn f_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nz}];
        Self::f_star_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(a), &mut o);
        out[..{nz}].copy_from_slice(&o);
    }}
    fn b_star(&self, q: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {bn}];
        Self::b_star_into({rt}::fixed(q), &mut o);
        out[..{bn}].copy_from_slice(&o);
    }}
    fn c_k(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nn}];
        Self::c_k_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(a), &mut o);
        out[..{nn}].copy_from_slice(&o);
    }}
    fn y_k(&self, set: {rt}::ParamSet, zd_dot: &[f64], zd: &[f64], e_z: &[f64], z: &[f64], q: &[f64], out: &mut [f64]) {{
        match set {{
            {rt}::ParamSet::Standard => {{
                let mut o = [0.0_f64; {yn}];
                Self::y_k_into({rt}::fixed(zd_dot), {rt}::fixed(zd), {rt}::fixed(e_z), {rt}::fixed(z), {rt}::fixed(q), &mut o);
                out[..{yn}].copy_from_slice(&o);
            }}
            {rt}::ParamSet::Base => {{
                let mut o = [0.0_f64; {ybn}];
                Self::y_k_base_into({rt}::fixed(zd_dot), {rt}::fixed(zd), {rt}::fixed(e_z), {rt}::fixed(z), {rt}::fixed(q), &mut o);
                out[..{ybn}].copy_from_slice(&o);
            }}
        }}
    }}
    fn control_terms(&self, set: {rt}::ParamSet, q: &[f64], z: &[f64], zd: &[f64], zd_dot: &[f64], e_z: &[f64], a: &[f64], y_a: &mut [f64], y_t_e: &mut [f64], b_star: &mut [f64]) {{
        match set {{
            {rt}::ParamSet::Standard => {{
                let mut o = <{rt}::ControlTerms<{nz}, {nu}, {p}>>::default();
                Self::control_terms_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(zd), {rt}::fixed(zd_dot), {rt}::fixed(e_z), {rt}::fixed(a), &mut o);
                o.write_into(y_a, y_t_e, b_star);
            }}
            {rt}::ParamSet::Base => {{
                let mut o = <{rt}::ControlTerms<{nz}, {nu}, {pb}>>::default();
                Self::control_terms_base_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(zd), {rt}::fixed(zd_dot), {rt}::fixed(e_z), {rt}::fixed(a), &mut o);
                o.write_into(y_a, y_t_e, b_star);
            }}
        }}
    }}
    fn plant_terms(&self, q: &[f64], z: &[f64], a: &[f64], u: &[f64], zdot: &mut [f64]) {{
        let mut o = [0.0_f64; {nz}];
        Self::plant_terms_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(a), {rt}::fixed(u), &mut o);
        zdot[..{nz}].copy_from_slice(&o);
    }}
}}
"#,
        gn = n * nz,
        nn = nz * nz,
        bn = nz * nu,
        yn = nz * p,
        ybn = nz * pb,
    )
}
