//! The README's firmware example, as written: its `Cargo.toml` lines, its
//! `build.rs` and its `src/lib.rs` are taken from README.md, put into a new
//! crate with a URDF at `robot/my_arm.urdf` (whose robot name differs from
//! the file name, as `ur5_robot.urdf` holding `ur5` does), and built offline.

mod common;

use std::path::Path;

use common::cargo_offline;

/// The fenced block of `lang` that follows the line containing `marker`.
fn block_after(readme: &str, marker: &str, lang: &str) -> String {
    let start = readme
        .find(marker)
        .unwrap_or_else(|| panic!("README has no '{marker}'"));
    let fence = format!("```{lang}\n");
    let before = readme[..start].rfind(&fence).map(|i| i + fence.len());
    let open = match before {
        Some(i) if !readme[i..start].contains("```") => i,
        _ => readme[start..]
            .find(&fence)
            .map(|i| start + i + fence.len())
            .unwrap(),
    };
    let close = open + readme[open..].find("```").unwrap();
    readme[open..close].to_string()
}

const ARM: &str = r#"<robot name="totally different name">
<link name="base"/>
<link name="upper"><inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
<link name="fore"><inertial><origin xyz="0.15 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<link name="finger"><inertial><mass value="0.1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
<joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
<joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
<joint name="gripper_finger_joint" type="prismatic"><parent link="fore"/><child link="finger"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
</robot>"#;

#[test]
fn readme_firmware_example_builds_as_written() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let manifest = block_after(&readme, "# Cargo.toml of your firmware crate", "toml");
    let build_rs = block_after(&readme, "// build.rs", "rust");
    let lib_rs = block_after(&readme, "// src/lib.rs", "rust");
    let codegen = concat!(env!("CARGO_MANIFEST_DIR"), "/codegen");
    assert!(manifest.contains("path/to/dynreg/codegen"), "{manifest}");
    let manifest = manifest.replace("path/to/dynreg/codegen", codegen);

    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let root = dir.path().join("firmware");
    std::fs::create_dir_all(root.join("src")).unwrap();
    std::fs::create_dir_all(root.join("robot")).unwrap();
    std::fs::write(
        root.join("Cargo.toml"),
        format!("[package]\nname = \"firmware\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n{manifest}\n[workspace]\n"),
    )
    .unwrap();
    std::fs::write(root.join("build.rs"), build_rs).unwrap();
    std::fs::write(root.join("src/lib.rs"), format!("#![no_std]\n{lib_rs}")).unwrap();
    std::fs::write(root.join("robot/my_arm.urdf"), ARM).unwrap();
    // The workspace's lock file pins the same dependency versions, so the
    // build works offline and reuses the shared target directory.
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.lock"),
        root.join("Cargo.lock"),
    )
    .unwrap();
    cargo_offline(
        &["build"],
        &root.join("Cargo.toml"),
        Path::new(concat!(env!("CARGO_TARGET_TMPDIR"), "/readme-example")),
    );
}
