//! Hostile modelDescription.xml files: DTDs and entity bombs, and each of the reader's
//! limits (input size, nodes, depth, attribute length, variables).

use std::time::{Duration, Instant};

use fmi2_host::description::{ModelDescription, ReaderLimits};

const FEEDTHROUGH: &str = include_str!("data/Feedthrough.xml");

fn minimal(extra_root_attrs: &str, inside: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g"{extra_root_attrs}>
  <CoSimulation modelIdentifier="M"/>
  {inside}
  <ModelVariables>
    <ScalarVariable name="a" valueReference="0"><Real/></ScalarVariable>
    <ScalarVariable name="b" valueReference="1"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
    )
}

#[test]
fn minimal_document_is_valid() {
    let md = ModelDescription::parse(&minimal("", "")).expect("valid");
    assert_eq!(md.model_variables.len(), 2);
}

#[test]
fn billion_laughs_fails_fast_without_expanding() {
    let mut dtd = String::from(
        "<?xml version=\"1.0\"?>\n<!DOCTYPE fmiModelDescription [\n  <!ENTITY lol \"lol\">\n",
    );
    for i in 1..=9 {
        let prev = if i == 1 {
            "lol".to_string()
        } else {
            format!("lol{}", i - 1)
        };
        let refs = format!("&{prev};").repeat(10);
        dtd.push_str(&format!("  <!ENTITY lol{i} \"{refs}\">\n"));
    }
    dtd.push_str("]>\n");
    let xml = minimal("", "")
        .replacen("<?xml version=\"1.0\"?>\n", &dtd, 1)
        .replace("guid=\"g\"", "guid=\"&lol9;\"");
    let t = Instant::now();
    let e = ModelDescription::parse(&xml).expect_err("DTD refused");
    assert!(
        t.elapsed() < Duration::from_millis(500),
        "{:?}",
        t.elapsed()
    );
    assert!(e.message.contains("DTD"), "{e}");
    assert_eq!(e.line, Some(2), "the <!DOCTYPE line");
}

#[test]
fn external_entities_are_refused() {
    let xml = minimal("", "").replacen(
        "<?xml version=\"1.0\"?>\n",
        "<?xml version=\"1.0\"?>\n<!DOCTYPE x [<!ENTITY xxe SYSTEM \"file:///etc/passwd\">]>\n",
        1,
    );
    let xml = xml.replace("guid=\"g\"", "guid=\"&xxe;\"");
    let e = ModelDescription::parse(&xml).expect_err("refused");
    assert!(e.to_string().contains("DTD"), "{e}");
    // Even an empty DTD: the file never needs one.
    let xml = minimal("", "").replacen(
        "<?xml version=\"1.0\"?>\n",
        "<!DOCTYPE fmiModelDescription>\n",
        1,
    );
    assert!(ModelDescription::parse(&xml).is_err());
}

#[test]
fn undefined_entities_are_well_formedness_errors_with_a_line() {
    let xml = minimal("", "").replace("guid=\"g\"", "guid=\"&nope;\"");
    let e = ModelDescription::parse(&xml).expect_err("refused");
    assert_eq!(e.line, Some(2));
    assert!(e.message.contains("not well-formed"), "{e}");
}

#[test]
fn input_size_is_bounded() {
    let xml = minimal("", "");
    let limits = ReaderLimits {
        max_input_bytes: xml.len() - 1,
        ..ReaderLimits::default()
    };
    let e = ModelDescription::parse_with(&xml, &limits).expect_err("too large");
    assert!(e.message.contains("exceed the limit"), "{e}");
    assert_eq!(e.line, None);
    let limits = ReaderLimits {
        max_input_bytes: xml.len(),
        ..ReaderLimits::default()
    };
    assert!(ModelDescription::parse_with(&xml, &limits).is_ok());
}

#[test]
fn from_file_reads_no_more_than_the_limit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("modelDescription.xml");
    let mut text = minimal("", "");
    text.push_str(&"<!-- padding -->\n".repeat(1000));
    std::fs::write(&p, &text).expect("write");
    let limits = ReaderLimits {
        max_input_bytes: 4096,
        ..ReaderLimits::default()
    };
    let e = ModelDescription::from_file_with(&p, &limits).expect_err("too large");
    assert!(e.message.contains("larger than the limit of 4096"), "{e}");
    assert!(ModelDescription::from_file(&p).is_ok());
}

#[test]
fn nesting_depth_is_bounded() {
    let nest = |n: usize| {
        format!(
            "<VendorAnnotations>{}{}</VendorAnnotations>",
            "<a>".repeat(n),
            "</a>".repeat(n)
        )
    };
    // Root (1) + VendorAnnotations (2) + 62 = 64: the default limit, accepted.
    assert!(ModelDescription::parse(&minimal("", &nest(62))).is_ok());
    let xml = minimal("", &nest(63));
    let e = ModelDescription::parse(&xml).expect_err("too deep");
    assert!(e.message.contains("deeper than 64"), "{e}");
    assert_eq!(e.element.as_deref(), Some("a"));
    assert_eq!(e.line, Some(4));
    let limits = ReaderLimits {
        max_depth: 200,
        ..ReaderLimits::default()
    };
    assert!(ModelDescription::parse_with(&xml, &limits).is_ok());
}

#[test]
fn very_deep_nesting_neither_overflows_nor_takes_long() {
    let n = 200_000;
    let xml = minimal("", &format!("{}{}", "<a>".repeat(n), "</a>".repeat(n)));
    let t = Instant::now();
    let e = ModelDescription::parse(&xml).expect_err("too deep");
    assert!(e.message.contains("deeper"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}

#[test]
fn attribute_length_is_bounded() {
    let long = "x".repeat((1 << 20) + 1);
    let xml = minimal(&format!(" description=\"{long}\""), "");
    let e = ModelDescription::parse(&xml).expect_err("too long");
    assert_eq!(e.attribute.as_deref(), Some("description"));
    assert_eq!(e.element.as_deref(), Some("fmiModelDescription"));
    assert!(e.message.contains("1048577 bytes"), "{e}");
    let limits = ReaderLimits {
        max_attribute_bytes: 2 << 20,
        ..ReaderLimits::default()
    };
    let md = ModelDescription::parse_with(&xml, &limits).expect("within the raised limit");
    assert_eq!(md.description.map(|d| d.len()), Some(long.len()));
}

#[test]
fn variable_count_is_bounded() {
    let limits = ReaderLimits {
        max_variables: 1,
        ..ReaderLimits::default()
    };
    let e = ModelDescription::parse_with(&minimal("", ""), &limits).expect_err("too many");
    assert_eq!(e.element.as_deref(), Some("ModelVariables"));
    assert!(
        e.message.contains("2 variables exceed the limit of 1"),
        "{e}"
    );
}

#[test]
fn node_count_is_bounded() {
    let limits = ReaderLimits {
        max_nodes: 10,
        ..ReaderLimits::default()
    };
    let e = ModelDescription::parse_with(FEEDTHROUGH, &limits).expect_err("too many nodes");
    assert!(e.message.contains("more than 10 XML nodes"), "{e}");
}

#[test]
fn the_defaults_are_documented_values() {
    let d = ReaderLimits::default();
    assert_eq!(d.max_input_bytes, 64 * 1024 * 1024);
    assert_eq!(d.max_depth, 64);
    assert_eq!(d.max_attribute_bytes, 1024 * 1024);
    assert_eq!(d.max_variables, 1_000_000);
    assert_eq!(d.max_nodes, 8_000_000);
    assert_eq!(d, ReaderLimits::DEFAULT);
}

#[test]
fn a_byte_order_mark_and_crlf_are_fine() {
    let xml = format!("\u{feff}{}", FEEDTHROUGH.replace('\n', "\r\n"));
    let md = ModelDescription::parse(&xml).expect("BOM and CRLF");
    let line = FEEDTHROUGH
        .lines()
        .position(|l| l.contains("name=\"Int32_output\""))
        .expect("there")
        + 1;
    assert_eq!(
        md.variable("Int32_output").map(|v| v.line),
        Some(line as u32)
    );
}

#[test]
fn garbage_and_empty_input() {
    for bad in ["", "   ", "garbage", "<", "<fmiModelDescription", "\0\0\0"] {
        let e = ModelDescription::parse(bad).expect_err("refused");
        assert!(!e.message.is_empty());
    }
}

#[test]
fn a_large_model_is_read_in_linear_time() {
    // 50 000 inputs and 50 000 outputs, each output depending on its input: a reader
    // with a quadratic step (line numbers, lookups, structure checks) takes minutes.
    let n = 50_000;
    let mut vars = String::new();
    let mut outs = String::new();
    for i in 0..n {
        vars.push_str(&format!(
            "<ScalarVariable name=\"u{i}\" valueReference=\"{i}\" causality=\"input\"><Real start=\"0\"/></ScalarVariable>\n"
        ));
    }
    for i in 0..n {
        vars.push_str(&format!(
            "<ScalarVariable name=\"y{i}\" valueReference=\"{}\" causality=\"output\"><Real/></ScalarVariable>\n",
            n + i
        ));
        outs.push_str(&format!(
            "<Unknown index=\"{}\" dependencies=\"{}\"/>\n",
            n + i + 1,
            i + 1
        ));
    }
    let xml = format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"Big\" guid=\"g\">\n<CoSimulation modelIdentifier=\"Big\"/>\n<ModelVariables>\n{vars}</ModelVariables>\n<ModelStructure><Outputs>\n{outs}</Outputs></ModelStructure>\n</fmiModelDescription>"
    );
    let t = Instant::now();
    let md = ModelDescription::parse(&xml).expect("valid");
    let elapsed = t.elapsed();
    assert_eq!(md.model_variables.len(), 2 * n);
    assert_eq!(
        md.variable("y49999").map(|v| v.line),
        Some(2 * n as u32 + 3)
    );
    let ft = md.output_feedthrough();
    assert_eq!(ft[123], (n + 123, vec![123]));
    assert!(elapsed < Duration::from_secs(20), "{elapsed:?}");
}
