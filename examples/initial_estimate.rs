//! The adaptive law from three initial estimates on a loaded rtr_2_0 (see
//! `mm_tool::initial_estimate`): prints the README's table.
//!
//!     cargo run --release --example initial_estimate

fn main() {
    match mm_tool::initial_estimate::compare(&mm_tool::compiled::Rtr20) {
        Ok(runs) => print!("{}", mm_tool::initial_estimate::table(&runs)),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
