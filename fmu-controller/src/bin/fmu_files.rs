//! Writes the non-binary files of PrcController.fmu (modelDescription.xml,
//! documentation/, resources/) into the directory given as the only argument;
//! `cosim package` adds the binary and zips.

fn main() {
    let dir = std::env::args_os()
        .nth(1)
        .expect("usage: prccontroller-fmu-files DIR");
    if let Err(e) = fmi2_slave::files::write_fmu_files::<prccontroller::PrcController>(
        std::path::Path::new(&dir),
    ) {
        eprintln!("prccontroller-fmu-files: {e}");
        std::process::exit(1);
    }
}
