//! `prccontroller-fmu-files DIR`: writes the non-binary files of PrcController.fmu
//! (with resources/) into DIR; the packager adds the binary and zips.

fn main() {
    fmi2_slave::files::main::<prccontroller::PrcController>()
}
