//! Links the engines' C libraries for the features that use them:
//! PocketSphinx and sphinxbase from Debian, and libvosk.so from the folder
//! tools/voice/fetch.sh unpacks it to, with an rpath so the binaries find
//! it at run time with no environment variables.

use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=HINT_VOSK_LIB_DIR");
    if std::env::var_os("CARGO_FEATURE_POCKETSPHINX").is_some() {
        println!("cargo:rustc-link-lib=dylib=pocketsphinx");
        println!("cargo:rustc-link-lib=dylib=sphinxbase");
    }
    if std::env::var_os("CARGO_FEATURE_VOSK").is_some() {
        let dir = vosk_lib_dir();
        if !dir.join("libvosk.so").exists() {
            println!(
                "cargo:warning=libvosk.so not in {}: run tools/voice/fetch.sh (or set HINT_VOSK_LIB_DIR)",
                dir.display()
            );
        }
        println!("cargo:rustc-link-search=native={}", dir.display());
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
    }
}

/// tools/voice/fetch.sh's default: one folder per machine (not per clone),
/// so a fresh clone on the same machine (CI) finds it without a download.
fn vosk_lib_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("HINT_VOSK_LIB_DIR") {
        return PathBuf::from(d);
    }
    let cache = std::env::var_os("HINT_VOICE_CACHE")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/hint-voice")))
        .unwrap_or_else(|| PathBuf::from("/var/cache/hint-voice"));
    cache.join("vosk-0.3.45")
}
