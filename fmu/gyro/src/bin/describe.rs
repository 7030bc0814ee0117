//! Print what the EigenGyro library's variable table gives: `modelDescription.xml`
//! (`xml`, validated first) or `documentation/index.html` (`html`).
//!
//! The library is a `cdylib`, which a binary cannot link, so the binary compiles the
//! same sources once more; `cargo xtask fmu` runs it and packages the output next to the
//! library, and the integration tests check that the packaged GUID is the one the library
//! accepts.

#[allow(dead_code)]
#[path = "../interface.rs"]
mod interface;
#[allow(dead_code)]
#[path = "../model.rs"]
mod model;
#[allow(dead_code)]
#[path = "../variables.rs"]
mod variables;

fn main() -> std::process::ExitCode {
    fmu::describe_main::<interface::EigenGyro>(
        std::env::args().nth(1).as_deref(),
        "eigengyro-describe",
    )
}
