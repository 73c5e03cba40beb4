//! Writes the non-binary files of ArmPlant.fmu (modelDescription.xml, documentation/)
//! into the directory given as the only argument; `cosim package` adds the binary and
//! zips. Kept as a binary of this crate so the files come from the very variable table
//! compiled into the FMU.

fn main() {
    let dir = std::env::args_os()
        .nth(1)
        .expect("usage: armplant-fmu-files DIR");
    if let Err(e) =
        fmi2_slave::files::write_fmu_files::<armplant::ArmPlant>(std::path::Path::new(&dir))
    {
        eprintln!("armplant-fmu-files: {e}");
        std::process::exit(1);
    }
}
