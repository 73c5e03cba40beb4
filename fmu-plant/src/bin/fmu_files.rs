//! `armplant-fmu-files DIR`: writes the non-binary files of ArmPlant.fmu into DIR; the
//! packager adds the binary and zips.

fn main() {
    fmi2_slave::files::main::<armplant::ArmPlant>()
}
