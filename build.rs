//! Generates the code of every shipped model into `OUT_DIR` through the
//! same `Config` entry point firmware users call from their own build.rs;
//! the list of modules is `models/registry.rs`.

use dynreg_codegen::{Columns, Config, Form, ParamKind, ScalarType};

macro_rules! registry {
    ($($(#[$doc:meta])* $module:ident: $file:literal, $params:ident, $scalar:ident, $form:ident, drive = $drive:literal, columns = $columns:ident;)*) => {
        fn register(config: &mut Config) {
            $(
                config
                    .model(concat!("models/", $file))
                    .module(stringify!($module))
                    .params(ParamKind::$params)
                    .scalar(ScalarType::$scalar)
                    .form(Form::$form)
                    .drive($drive);
                registry!(@columns config, $columns);
            )*
        }
    };
    (@columns $config:ident, Default) => {};
    (@columns $config:ident, $columns:ident) => {
        $config.columns(Columns::$columns);
    };
}

include!("models/registry.rs");

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=models/registry.rs");
    let mut config = Config::new();
    register(&mut config);
    if let Err(e) = config.generate() {
        eprintln!("dynreg code generation failed: {e}");
        std::process::exit(1);
    }
}
