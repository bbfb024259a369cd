//! Property and mutation fuzzing of the URDF and DH readers and of the
//! generator on what they accept: no input panics, every rejection is a
//! message naming the file, and every accepted small model generates code
//! that parses and defines only the usual items.
//!
//! The regression corpus (`tests/fuzz-corpus/`: hostile names, deep
//! nesting, huge and tiny numbers, mimic edge cases) is read as is and
//! used as mutation seeds beside the shipped models. CI runs a bounded
//! number of cases; the ignored `*_long` tests run many more:
//! `cargo test --release --test fuzz -- --ignored` (about a minute per
//! 10 000 cases on this machine).

use std::path::Path;

use dynreg_codegen::base_parameters::base_parameters;
use dynreg_codegen::generate::{GenerateOptions, module_source};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::{LoadOptions, Model, dh, urdf};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

const CI_CASES: u32 = 300;
const LONG_CASES: u32 = 20_000;

/// Fragments that reach the readers' interesting paths when spliced in.
const DICTIONARY: &[&str] = &[
    "<joint",
    "</joint>",
    "<link",
    "</link>",
    "<mimic joint=\"link1_joint\" multiplier=\"-2\"/>",
    "<mimic joint=\"ghost\"/>",
    "type=\"fixed\"",
    "type=\"prismatic\"",
    "type=\"floating\"",
    "&#10;",
    "&amp;",
    "\"",
    "'",
    "<",
    ">",
    "<!--",
    "-->",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "1e-320",
    "-0",
    "0 0 0",
    "[[link]]",
    "[payload]",
    "separate = true",
    "= [",
    "]",
    "\n",
    "\\u202e",
    "}",
    "*/",
];

fn seeds() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut seeds: Vec<(String, String)> = [
        "puma560.urdf",
        "kuka_like_7dof.urdf",
        "puma560.toml",
        "case_study_4dof.toml",
    ]
    .iter()
    .map(|f| {
        (
            f.to_string(),
            std::fs::read_to_string(root.join("models").join(f)).unwrap(),
        )
    })
    .collect();
    for entry in std::fs::read_dir(root.join("tests/fuzz-corpus")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        seeds.push((name, std::fs::read_to_string(&path).unwrap()));
    }
    seeds.sort();
    seeds
}

/// One edit: delete, duplicate or overwrite a byte range, or splice in a
/// dictionary fragment.
type Edit = (usize, usize, u8, u8);

fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, len, op, byte) in edits {
        if bytes.is_empty() {
            break;
        }
        let at = at % bytes.len();
        let end = (at + len % 16).min(bytes.len());
        match op % 4 {
            0 => {
                bytes.drain(at..end);
            }
            1 => {
                let chunk = bytes[at..end].to_vec();
                bytes.splice(at..at, chunk);
            }
            2 => bytes[at] = byte,
            _ => {
                let word = DICTIONARY[usize::from(byte) % DICTIONARY.len()].as_bytes();
                bytes.splice(at..at, word.iter().copied());
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Reads `text` as `file`'s format; accepted small models are generated.
fn exercise(file: &str, text: &str) {
    let result = if file.ends_with(".toml") {
        dh::from_str(text, file, &LoadOptions::default())
    } else {
        urdf::from_str(text, file, &LoadOptions::default())
    };
    match result {
        Ok(model) => generate_small(&model),
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.starts_with(file),
                "error does not name the file: {message}"
            );
        }
    }
}

fn generate_small(model: &Model) {
    if model.dof() > 3 {
        return;
    }
    // The base parameters: a set, or the clear error of a regressor that
    // overflows (huge lengths), never a panic or an endless SVD.
    let layout = ParamLayout::new(ParamKind::Ten, model.has_drive_terms());
    if let Err(e) = base_parameters(model, layout, 0) {
        assert!(e.contains("not finite"), "{e}");
    }
    let options = GenerateOptions {
        size_budget: 50_000,
        ..GenerateOptions::default()
    };
    if let Ok((text, _)) = module_source(model, &options) {
        let file = syn::parse_file(&text).expect("generated code parses");
        for item in &file.items {
            assert!(expected_item(item), "unexpected item in generated code");
        }
    }
}

/// Constants, functions and type aliases, the one `NonFinite` enum and the
/// `checked` module of functions: nothing a model's text could add.
fn expected_item(item: &syn::Item) -> bool {
    match item {
        syn::Item::Const(_) | syn::Item::Fn(_) | syn::Item::Type(_) => true,
        syn::Item::Enum(e) => e.ident == "NonFinite",
        syn::Item::Mod(m) => {
            let items = m.content.as_ref().map_or(&[][..], |(_, items)| items);
            m.ident == "checked"
                && items.iter().all(|i| match i {
                    syn::Item::Fn(_) => true,
                    syn::Item::Use(u) => quote::quote!(#u).to_string() == "use super :: * ;",
                    _ => false,
                })
        }
        _ => false,
    }
}

fn run_mutations(cases: u32) {
    let seeds = seeds();
    let strategy = (0..seeds.len(), prop::collection::vec(any::<Edit>(), 1..8));
    TestRunner::new(Config::with_cases(cases))
        .run(&strategy, |(seed, edits)| {
            let (file, text) = &seeds[seed];
            exercise(file, &mutate(text, &edits));
            Ok(())
        })
        .unwrap();
}

fn run_arbitrary(cases: u32) {
    TestRunner::new(Config::with_cases(cases))
        .run(&".{0,400}", |text| {
            exercise("fuzz.urdf", &text);
            exercise("fuzz.toml", &text);
            Ok(())
        })
        .unwrap();
}

#[test]
fn regression_corpus_reads_without_panic() {
    for (file, text) in seeds() {
        exercise(&file, &text);
    }
}

#[test]
fn mutated_models_never_panic() {
    run_mutations(CI_CASES);
}

#[test]
fn arbitrary_text_never_panics() {
    run_arbitrary(CI_CASES);
}

#[test]
#[ignore = "long fuzzing run: cargo test --release --test fuzz -- --ignored"]
fn mutated_models_never_panic_long() {
    run_mutations(LONG_CASES);
}

#[test]
#[ignore = "long fuzzing run: cargo test --release --test fuzz -- --ignored"]
fn arbitrary_text_never_panics_long() {
    run_arbitrary(LONG_CASES);
}
