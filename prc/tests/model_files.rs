//! Malformed model files give errors that name the element and the problem
//! (docs/interface.md §2: the model lives in a user-editable TOML file).

use prc::model::TfModel;
use prc::realization::ccf16;

const ARM: &str = include_str!("../../models/arm.toml");

/// Writes `text` to a file in a fresh temporary folder (removed on return, also when a
/// test fails) and reads it back as a model.
fn load(tag: &str, text: &str) -> Result<TfModel, String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{tag}.toml"));
    std::fs::write(&path, text).unwrap();
    TfModel::from_file(&path).map_err(|e| e.to_string())
}

/// The arm file with the table `[elem]` given a new body.
fn arm_with(elem: &str, body: &str) -> String {
    let start = ARM.find(&format!("[{elem}]")).unwrap();
    let end = ARM[start + 1..]
        .find("\n[")
        .map_or(ARM.len(), |k| start + 1 + k + 1);
    format!("{}[{elem}]\n{body}\n{}", &ARM[..start], &ARM[end..])
}

#[test]
fn arm_file_loads_and_realizes() {
    let m = load("arm", ARM).unwrap();
    assert_eq!(m, TfModel::arm());
    assert_eq!(ccf16(&m).unwrap().n_states(), 44);
}

#[test]
fn missing_element() {
    let start = ARM.find("[G12]").unwrap();
    let end = ARM.find("[G21]").unwrap();
    let text = format!("{}{}", &ARM[..start], &ARM[end..]);
    assert_eq!(load("missing", &text).unwrap_err(), "G12: missing");
}

#[test]
fn non_numeric_coefficient() {
    let text = arm_with(
        "G21",
        "num = [-0.16, -8.7, -194, \"abc\", -1.78e4, -6.64e4, 0, 0]\n\
         den = [5.25e-5, 0.014, 0.67, 17.9, 316, 3963, 3.6e4, 2.42e5, 1.1e6, 3.5e6, 5.3e6]",
    );
    assert_eq!(
        load("nonnum", &text).unwrap_err(),
        "G21.num[3]: not a number (found string \"abc\")"
    );
}

#[test]
fn improper_transfer_function() {
    let text = arm_with(
        "G11",
        "num = [1, 0.16, 14.51, 578.2, 1.392e4, 2.26e5, 2.58e6, 2.09e7, 1.17e8, 4.21e8, 7.6e8, 1, 2]\n\
         den = [0.01463, 0.91, 31.2, 714.1, 1.19e4, 1.45e5, 1.4e6, 1.01e7, 5.7e7, 2.3e8, 5.9e8, 7.6e8]",
    );
    assert_eq!(
        load("improper", &text).unwrap_err(),
        "G11: improper transfer function (numerator degree 12 > denominator degree 11)"
    );
}

#[test]
fn direct_feedthrough() {
    let text = arm_with("G12", "num = [2, 1, 1]\nden = [1, 3, 2]");
    let e = load("feedthrough", &text).unwrap_err();
    assert_eq!(
        e,
        "G12: not strictly proper (numerator degree 2 = denominator degree 2): \
         direct feedthrough not supported"
    );
}

#[test]
fn zero_leading_denominator_coefficient() {
    let text = arm_with("G22", "num = [1, 2]\nden = [0, 1, 2, 3]");
    assert_eq!(
        load("zerolead", &text).unwrap_err(),
        "G22: leading denominator coefficient is zero"
    );
}

#[test]
fn syntax_error_has_line_information() {
    let text = ARM.replace("[G21]", "[G21");
    let e = load("syntax", &text).unwrap_err();
    let line = ARM[..ARM.find("[G21]").unwrap()].lines().count() + 1;
    assert!(e.starts_with("TOML syntax error:"), "{e}");
    assert!(e.contains(&format!("line {line}")), "{e}");
}

#[test]
fn unknown_extra_element() {
    let text = format!("{ARM}\n[G31]\nnum = [1]\nden = [1, 1]\n");
    let e = load("extra", &text).unwrap_err();
    assert!(
        e.starts_with(
            "G31: unknown key (not an element of a model with 2 output(s) and 2 input(s)"
        ),
        "{e}"
    );
}
