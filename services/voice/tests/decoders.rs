//! The real decoders on espeak-ng clips (tools/voice/clips.sh makes them):
//! in-grammar accuracy and out-of-grammar rejection, as the issue asks.

mod support;

use support::*;

fn score(config: &str, dir: &std::path::Path) -> (usize, usize, Vec<String>) {
    let files = wavs(dir);
    let results = decode(&repo_root().join(config), &files);
    assert_eq!(results.len(), files.len());
    let mut ok = 0;
    let mut misses = Vec::new();
    for r in &results {
        if r.command == expected(&r.file) {
            ok += 1;
        } else {
            misses.push(format!(
                "{}: heard {:?} -> {:?} ({:?})",
                r.file.display(),
                r.text,
                r.command,
                r.why
            ));
        }
    }
    eprintln!(
        "{config} on {}: {ok}/{} as expected",
        dir.display(),
        results.len()
    );
    for m in &misses {
        eprintln!("  {m}");
    }
    (ok, results.len(), misses)
}

#[cfg(feature = "pocketsphinx")]
#[test]
fn pocketsphinx_gets_ninety_percent_of_the_english_commands() {
    let (ok, n, misses) = score("deploy/lab/voice-pocketsphinx-en.toml", &clips().join("en"));
    assert_eq!(n, 20);
    assert!(ok * 10 >= n * 9, "{ok}/{n}: {misses:#?}");
}

#[cfg(feature = "pocketsphinx")]
#[test]
fn pocketsphinx_gives_no_hint_for_nine_in_ten_out_of_grammar_clips() {
    let (ok, n, misses) = score(
        "deploy/lab/voice-pocketsphinx-en.toml",
        &clips().join("oog-en"),
    );
    assert_eq!(n, 10);
    assert!(ok >= 9, "{ok}/{n}: {misses:#?}");
}

#[cfg(feature = "vosk")]
#[test]
fn vosk_korean_gets_left_right_and_stop() {
    let files: Vec<_> = wavs(&clips().join("ko"));
    let results = decode(&repo_root().join("deploy/lab/voice-vosk-ko.toml"), &files);
    let mut all = 0;
    let mut key_ok = 0;
    let mut key_n = 0;
    for r in &results {
        let exp = expected(&r.file);
        all += (r.command == exp) as usize;
        if matches!(exp.as_deref(), Some("left" | "right" | "stop")) {
            key_n += 1;
            key_ok += (r.command == exp) as usize;
        } else {
            eprintln!(
                "  (not required) {}: {:?} -> {:?}",
                r.file.display(),
                r.text,
                r.command
            );
        }
    }
    eprintln!(
        "vosk-ko: {all}/{} of all five words, {key_ok}/{key_n} of left/right/stop",
        results.len()
    );
    assert_eq!(key_n, 9);
    assert_eq!(key_ok, key_n, "{results:#?}");
    assert!(all >= 12, "{all}/15 of all five words");
}

#[cfg(feature = "vosk")]
#[test]
fn vosk_korean_gives_no_hint_for_nine_in_ten_out_of_grammar_clips() {
    let (ok, n, misses) = score("deploy/lab/voice-vosk-ko.toml", &clips().join("oog-ko"));
    assert_eq!(n, 10);
    assert!(ok >= 9, "{ok}/{n}: {misses:#?}");
}
