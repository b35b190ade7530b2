//! Compiling GLSL to SPIR-V from a `build.rs` with `glslc`, the one way all of Lucent's GPU
//! crates build their shaders: outputs go to `OUT_DIR/<name>.spv`, every source and include is
//! watched for changes, and a missing or failing `glslc` stops the build with a clear message.
//! `GLSLC=/path/to/glslc` selects another compiler.

use std::path::{Path, PathBuf};
use std::process::Command;

/// File extensions that are shader stages (others, like `.glsl`, are only included).
pub const STAGES: &[&str] = &[
    "vert", "frag", "comp", "rgen", "rmiss", "rchit", "rahit", "rint", "rcall",
];

/// A set of compile options for one crate's shaders.
#[derive(Debug, Clone)]
pub struct Glsl {
    crate_name: String,
    glslc: String,
    out: PathBuf,
    includes: Vec<PathBuf>,
    target_env: String,
    optimize: bool,
}

fn sorted_entries(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

fn watch(dir: &Path) {
    println!("cargo:rerun-if-changed={}", dir.display());
    for p in sorted_entries(dir) {
        println!("cargo:rerun-if-changed={}", p.display());
    }
}

fn is_stage(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| STAGES.contains(&e))
}

impl Glsl {
    /// Options for the crate being built (`crate_name` appears in error messages). Targets
    /// Vulkan 1.2 (needed for ray-tracing stages) with optimization on.
    pub fn new(crate_name: &str) -> Glsl {
        println!("cargo:rerun-if-env-changed=GLSLC");
        Glsl {
            crate_name: crate_name.to_owned(),
            glslc: std::env::var("GLSLC").unwrap_or_else(|_| "glslc".to_owned()),
            out: PathBuf::from(
                std::env::var("OUT_DIR").expect("cargo sets OUT_DIR for build scripts"),
            ),
            includes: Vec::new(),
            target_env: "vulkan1.2".to_owned(),
            optimize: true,
        }
    }

    /// The crate's own folder (`CARGO_MANIFEST_DIR`).
    pub fn manifest_dir() -> PathBuf {
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"))
    }

    /// Adds an include folder (and watches its files).
    pub fn include(mut self, dir: impl AsRef<Path>) -> Glsl {
        watch(dir.as_ref());
        self.includes.push(dir.as_ref().to_owned());
        self
    }

    /// `--target-env` (default `vulkan1.2`).
    pub fn target_env(mut self, env: &str) -> Glsl {
        env.clone_into(&mut self.target_env);
        self
    }

    /// `-O` on or off (reflection tests need names the optimizer strips).
    pub fn optimize(mut self, on: bool) -> Glsl {
        self.optimize = on;
        self
    }

    /// Compiles one source to `OUT_DIR/<output_name>.spv` with `-D` defines.
    pub fn compile(&self, src: &Path, output_name: &str, defines: &[&str]) {
        println!("cargo:rerun-if-changed={}", src.display());
        let dst = self.out.join(format!("{output_name}.spv"));
        let mut cmd = Command::new(&self.glslc);
        cmd.arg(format!("--target-env={}", self.target_env));
        if self.optimize {
            cmd.arg("-O");
        }
        for i in &self.includes {
            cmd.arg("-I").arg(i);
        }
        for d in defines {
            cmd.arg(format!("-D{d}"));
        }
        match cmd.arg(src).arg("-o").arg(&dst).output() {
            Err(e) => panic!(
                "\n\n{}: could not run `{}` ({e}).\nThe shaders need glslc (Debian/Ubuntu: `apt-get install glslc`, or \
                 the Vulkan SDK; scripts/setup.sh installs it). Set GLSLC=/path/to/glslc to use another binary.\n\n",
                self.crate_name, self.glslc
            ),
            Ok(o) if !o.status.success() => panic!(
                "\n\n{}: glslc failed on {} ({output_name}):\n{}{}\n",
                self.crate_name,
                src.display(),
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            ),
            Ok(_) => {}
        }
    }

    /// Compiles every stage file of `dir` to `OUT_DIR/<file name>.spv` (and watches the folder).
    pub fn compile_dir(&self, dir: impl AsRef<Path>) {
        watch(dir.as_ref());
        for src in sorted_entries(dir.as_ref())
            .into_iter()
            .filter(|p| is_stage(p))
        {
            let name = src
                .file_name()
                .expect("a file name")
                .to_string_lossy()
                .into_owned();
            self.compile(&src, &name, &[]);
        }
    }
}
