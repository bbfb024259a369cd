//! A model is untrusted input: hostile robot, link and joint names (quotes,
//! backslashes, comment ends, braces, line breaks, bidi controls, keywords,
//! empty and huge names) in URDF and DH files either give a clear error or
//! a crate whose manifest and source contain exactly what a benign model
//! gives, with the names round-tripped as string data. One hostile crate
//! is also built offline with cargo and inspected with `cargo metadata`.

use std::collections::BTreeSet;
use std::path::Path;

mod common;

use common::cargo_offline;
use dynreg_codegen::generate::GenerateOptions;
use dynreg_codegen::standalone::{CrateTarget, write_crate};
use dynreg_codegen::{Config, LoadOptions, Model, dh, sanitize, urdf};

fn corpus() -> Vec<String> {
    let mut names: Vec<String> = [
        "plain",
        "",
        "\"",
        "a\"b",
        "back\\slash\\",
        "*/ pub fn evil() {} /*",
        "}",
        "}\n#[no_mangle] pub fn evil() {}\n{",
        "x\n[dependencies.evil]\npath = \"/tmp/evil\"",
        "line\r\nbreak",
        "tab\there",
        "fn",
        "self",
        "r#type",
        "ünïcødé 日本語 🤖",
        "bidi \u{202e}gnp.exe\u{202c} \u{2066}x\u{2069}",
        "sep\u{2028}arator\u{2029}",
        "zero\u{200b}width\u{feff}",
        "--------",
        "123",
        "a b",
        "a_b",
        "a-b",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    names.push("x".repeat(100_000));
    names
}

/// XML attribute text: markup characters and every control character as
/// references, so the URDF reader sees the exact name.
fn xml_attr(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c if c.is_control() => out.push_str(&format!("&#{};", c as u32)),
            c => out.push(c),
        }
    }
    out
}

const INERTIAL: &str = r#"<inertial><origin xyz="0.1 0 0"/><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

/// A 2-DOF URDF with `name` as the robot name, `name`-derived link names
/// and joint names (distinct by suffix).
fn urdf_text(name: &str) -> String {
    let n = xml_attr(name);
    format!(
        r#"<robot name="{n}"><link name="{n}base"/><link name="{n}1">{INERTIAL}</link><link name="{n}2">{INERTIAL}</link>
<joint name="{n}j1" type="revolute"><parent link="{n}base"/><child link="{n}1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
<joint name="{n}j2" type="revolute"><parent link="{n}1"/><child link="{n}2"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>"#
    )
}

fn dh_text(name: &str) -> String {
    let q = toml::Value::String(name.to_string()).to_string();
    let q1 = toml::Value::String(format!("{name}1")).to_string();
    let q2 = toml::Value::String(format!("{name}2")).to_string();
    format!(
        "name = {q}\nconvention = \"modified\"\nangle_unit = \"deg\"\nproducts_of_inertia = \"tensor\"\n\
         [[link]]\nname = {q1}\nalpha = 0.0\na = 0.0\nd = 0.0\nmass = 2.0\ncom = [0.1, 0.0, 0.0]\ninertia = [0.1, 0.1, 0.1, 0.0, 0.0, 0.0]\n\
         [[link]]\nname = {q2}\nalpha = 90.0\na = 0.5\nd = 0.0\nmass = 2.0\ncom = [0.1, 0.0, 0.0]\ninertia = [0.1, 0.1, 0.1, 0.0, 0.0, 0.0]\n"
    )
}

/// Every item of a generated source file as `kind name`, and every
/// attribute path, so two files can be compared for what they define.
fn items_and_attributes(source: &str) -> (BTreeSet<String>, BTreeSet<String>) {
    let file = syn::parse_file(source).expect("generated source parses");
    let mut items = BTreeSet::new();
    let mut attributes: BTreeSet<String> = file
        .attrs
        .iter()
        .map(|a| format!("inner {}", quote_path(a)))
        .collect();
    add_items(&file.items, "", &mut items, &mut attributes);
    (items, attributes)
}

/// `items` as `kind name` under `prefix` (a module's items under its
/// name), their attribute paths into `attributes`.
fn add_items(
    items: &[syn::Item],
    prefix: &str,
    names: &mut BTreeSet<String>,
    attributes: &mut BTreeSet<String>,
) {
    for item in items {
        let (kind, name, attrs) = match item {
            syn::Item::Const(c) => ("const", c.ident.to_string(), &c.attrs),
            syn::Item::Fn(f) => ("fn", f.sig.ident.to_string(), &f.attrs),
            syn::Item::Type(t) => ("type", t.ident.to_string(), &t.attrs),
            syn::Item::Enum(e) => ("enum", e.ident.to_string(), &e.attrs),
            syn::Item::Use(u) => ("use", quote::quote!(#u).to_string(), &u.attrs),
            syn::Item::Mod(m) => {
                let inner = m.content.as_ref().map_or(&[][..], |(_, items)| items);
                add_items(inner, &format!("{prefix}{}::", m.ident), names, attributes);
                ("mod", m.ident.to_string(), &m.attrs)
            }
            other => panic!("unexpected item kind: {}", quote::quote!(#other)),
        };
        names.insert(format!("{prefix}{kind} {name}"));
        attributes.extend(attrs.iter().map(quote_path));
    }
}

fn quote_path(a: &syn::Attribute) -> String {
    let path = a.path();
    quote::quote!(#path).to_string()
}

fn string_array(source: &str, name: &str) -> Vec<String> {
    let file = syn::parse_file(source).unwrap();
    for item in &file.items {
        if let syn::Item::Const(c) = item
            && c.ident == name
            && let syn::Expr::Array(array) = &*c.expr
        {
            return array
                .elems
                .iter()
                .map(|e| match e {
                    syn::Expr::Lit(syn::ExprLit {
                        lit: syn::Lit::Str(s),
                        ..
                    }) => s.value(),
                    other => panic!("not a string literal: {}", quote::quote!(#other)),
                })
                .collect();
        }
    }
    panic!("no const {name}")
}

fn write(model: &Model, dir: &Path) -> (String, String) {
    let target = CrateTarget {
        dir,
        module: Some("robot"),
        force: false,
    };
    write_crate(model, &GenerateOptions::default(), target).expect("crate written");
    (
        std::fs::read_to_string(dir.join("Cargo.toml")).unwrap(),
        std::fs::read_to_string(dir.join("src/lib.rs")).unwrap(),
    )
}

fn check_manifest(manifest: &str, name: &str) {
    let parsed: toml::Table = manifest
        .parse()
        .unwrap_or_else(|e| panic!("{e}\n{manifest}"));
    let keys = |t: &toml::Table| t.keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&parsed), ["dependencies", "package", "workspace"]);
    assert_eq!(keys(parsed["dependencies"].as_table().unwrap()), ["libm"]);
    let package = parsed["package"].as_table().unwrap();
    assert_eq!(
        keys(package),
        ["description", "edition", "name", "publish", "version"]
    );
    assert_eq!(package["name"].as_str(), Some("robot-dynamics"));
    assert!(parsed["workspace"].as_table().unwrap().is_empty());
    for line in manifest.lines().filter(|l| l.starts_with('#')) {
        assert!(line.starts_with("# @generated"), "comment line {line:?}");
    }
    let description = package["description"].as_str().unwrap();
    assert!(
        !description.chars().any(char::is_control),
        "{name:?}: {description:?}"
    );
}

#[test]
fn hostile_names_cannot_change_the_generated_crate() {
    let dir = tempfile::tempdir().unwrap();
    let benign =
        urdf::from_str(&urdf_text("plain"), "plain.urdf", &LoadOptions::default()).unwrap();
    let (_, benign_lib) = write(&benign, &dir.path().join("benign"));
    let expected = items_and_attributes(&benign_lib);
    let mut accepted = 0;
    for (k, name) in corpus().iter().enumerate() {
        for (format, text) in [("urdf", urdf_text(name)), ("dh", dh_text(name))] {
            let file = format!("hostile{k}.{format}");
            let loaded = match format {
                "urdf" => urdf::from_str(&text, &file, &LoadOptions::default()),
                _ => dh::from_str(&text, &file, &LoadOptions::default()),
            };
            let model = match loaded {
                Ok(model) => model,
                Err(e) => {
                    let message = e.to_string();
                    assert!(message.contains(&file) && message.len() < 2000, "{message}");
                    continue;
                }
            };
            accepted += 1;
            let crate_dir = dir.path().join(format!("{format}{k}"));
            let (manifest, lib) = write(&model, &crate_dir);
            check_manifest(&manifest, name);
            assert_eq!(
                items_and_attributes(&lib),
                expected,
                "{format} name {name:?} changed what the crate defines"
            );
            assert_eq!(string_array(&lib, "JOINT_NAMES"), model.joint_names());
            for line in lib.lines().filter(|l| l.trim_start().starts_with("//")) {
                assert!(line.chars().count() < 400, "comment line too long");
            }
            match sanitize::module_ident(&model.name) {
                Ok(m) => assert!(sanitize::check_module_ident(&m).is_ok()),
                Err(e) => assert!(e.contains("--name"), "{e}"),
            }
        }
    }
    assert!(
        accepted > 30,
        "only {accepted} hostile models were accepted"
    );
}

#[test]
fn hostile_crate_builds_offline_and_cargo_reads_its_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let name = "x\"\n[dependencies.evil]\npath = \"../evil\"\n\u{202e}*/ }";
    let model = urdf::from_str(&urdf_text(name), "evil.urdf", &LoadOptions::default()).unwrap();
    let crate_dir = dir.path().join("robot");
    write(&model, &crate_dir);
    let manifest = crate_dir.join("Cargo.toml");
    let target = dir.path().join("target");
    let json = cargo_offline(
        &["metadata", "--format-version", "1", "--no-deps"],
        &manifest,
        &target,
    );
    assert!(json.contains("\"name\":\"robot-dynamics\""));
    assert!(!json.contains("\"name\":\"evil\""), "{json}");
    cargo_offline(&["build"], &manifest, &target);
}

#[test]
fn module_names_that_sanitise_alike_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for file in ["my-arm.urdf", "my_arm.urdf"] {
        std::fs::write(dir.path().join(file), urdf_text("arm")).unwrap();
    }
    let err = Config::new()
        .model(dir.path().join("my-arm.urdf"))
        .model(dir.path().join("my_arm.urdf"))
        .out_dir(dir.path().join("out"))
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("module name 'my_arm' is already used"),
        "{err}"
    );
    let err = Config::new()
        .model(dir.path().join("my_arm.urdf"))
        .module("../escape")
        .out_dir(dir.path().join("out"))
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap_err()
        .to_string();
    assert!(err.contains("not a usable module name"), "{err}");
}

#[test]
fn crate_directory_not_written_by_dynreg_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let model = urdf::from_str(&urdf_text("arm"), "arm.urdf", &LoadOptions::default()).unwrap();
    let theirs = dir.path().join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("Cargo.toml"), "[package]\nname = \"mine\"\n").unwrap();
    let target = CrateTarget {
        dir: &theirs,
        module: Some("arm"),
        force: false,
    };
    let err = write_crate(&model, &GenerateOptions::default(), target)
        .unwrap_err()
        .to_string();
    assert!(err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read_to_string(theirs.join("Cargo.toml")).unwrap(),
        "[package]\nname = \"mine\"\n"
    );
    // Ours (rewritten) and forced are fine.
    let ours = dir.path().join("ours");
    write(&model, &ours);
    write(&model, &ours);
    let forced = CrateTarget {
        force: true,
        ..target
    };
    write_crate(&model, &GenerateOptions::default(), forced).unwrap();
}
