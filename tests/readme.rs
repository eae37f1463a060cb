//! The README's `[dependencies]` snippets name this crate's version and
//! the versions of rand and rand_xoshiro it is built with, so that copying
//! them gives a build that works.

/// The `toml` code blocks of the README.
fn toml_blocks() -> Vec<String> {
    let readme = include_str!("../README.md");
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in readme.lines() {
        match (&mut current, line.trim_end()) {
            (None, "```toml") => current = Some(String::new()),
            (Some(_), "```") => blocks.extend(current.take()),
            (Some(block), _) => {
                block.push_str(line);
                block.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

/// The version requirement of `name` in a block of `[dependencies]` lines:
/// `name = "v"` or `name = { version = "v", … }`.
fn requirement<'a>(block: &'a str, name: &str) -> Option<&'a str> {
    let line = block
        .lines()
        .find(|l| l.split('=').next().is_some_and(|key| key.trim() == name))?;
    let value = &line[line.find('=')? + 1..];
    let value = match value.find("version") {
        Some(at) => &value[at + "version".len()..],
        None => value,
    };
    let start = value.find('"')? + 1;
    let end = start + value[start..].find('"')?;
    Some(&value[start..end])
}

/// Whether requirement `req` ("0.1", "0.10") admits version `version`
/// under cargo's caret rule for 0.x versions: the same major and minor.
fn admits(req: &str, version: &str) -> bool {
    let parts = |v: &str| v.split('.').map(str::to_owned).collect::<Vec<_>>();
    let (r, v) = (parts(req), parts(version));
    r.len() >= 2 && v.len() >= 2 && r[0] == v[0] && r[1] == v[1]
}

/// Every snippet names this package (`ris-reservoir`, not the registry's
/// unrelated `ris`) at a requirement that admits this version, and its
/// rand and rand_xoshiro at those of Cargo.toml.
#[test]
fn dependency_snippets_match_the_manifest() {
    let manifest = include_str!("../Cargo.toml");
    let dependencies = &manifest[manifest
        .find("[dependencies]")
        .expect("a [dependencies] table")..];
    let blocks = toml_blocks();
    assert!(blocks.len() >= 2, "both snippets: {blocks:?}");
    for block in &blocks {
        assert!(block.contains("[dependencies]"), "{block}");
        let package = env!("CARGO_PKG_NAME");
        let ours = requirement(block, package).unwrap_or_else(|| panic!("a {package} line"));
        assert!(
            admits(ours, env!("CARGO_PKG_VERSION")),
            "{package} = {ours}"
        );
        for name in ["rand", "rand_xoshiro"] {
            if let Some(wanted) = requirement(block, name) {
                let ours = requirement(dependencies, name).expect("in Cargo.toml");
                assert_eq!(wanted, ours, "{name}");
            }
        }
    }
    assert!(
        blocks
            .iter()
            .any(|b| b.contains("default-features = false"))
    );
}

/// The lines of code of the sampling core (the modules `src/lib.rs`
/// compiles without features): lines that are neither blank nor comments,
/// before each file's unit tests.
fn core_lines() -> usize {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(root.join("lib.rs")).expect("src/lib.rs");
    let mut files = vec![root.join("lib.rs")];
    let mut gated = false;
    for line in lib.lines().map(str::trim) {
        if line.starts_with("#[cfg(feature") {
            gated = true;
            continue;
        }
        let name = line
            .strip_prefix("pub mod ")
            .or_else(|| line.strip_prefix("mod "))
            .and_then(|rest| rest.strip_suffix(';'));
        if let Some(name) = name
            && !gated
        {
            let file = root.join(format!("{name}.rs"));
            if file.exists() {
                files.push(file);
            } else {
                let dir = std::fs::read_dir(root.join(name)).expect("a module folder");
                files.extend(dir.map(|e| e.expect("an entry").path()));
            }
        }
        gated = false;
    }
    files
        .iter()
        .map(|file| {
            let text = std::fs::read_to_string(file).expect("a source file");
            let code = text.split("#[cfg(test)]\nmod tests").next().unwrap_or("");
            code.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("//"))
                .count()
        })
        .sum()
}

/// The README states the core's size within 5% of the count.
#[test]
fn core_size_is_stated() {
    let lines = core_lines();
    println!("the sampling core: {lines} lines of code");
    let readme = include_str!("../README.md");
    let at = readme.find(" lines of code").expect("the core's size");
    let stated: usize = readme[..at]
        .rsplit("about ")
        .next()
        .expect("about N")
        .replace(' ', "")
        .parse()
        .expect("a number");
    let off = stated.abs_diff(lines) as f64 / lines as f64;
    assert!(off < 0.05, "README says {stated}, the core has {lines}");
}
