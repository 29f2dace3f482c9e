//! The phrase table's rules, one behaviour per test.

use super::*;

fn korean() -> Vocabulary {
    hint_runtime::parse_toml(
        r#"
        language = "ko"
        fillers = ["좀"]
        [commands]
        left = ["왼쪽", "왼쪽 으로"]
        right = ["오른쪽", "오른쪽 으로"]
        straight = ["앞으로"]
        back = ["뒤로"]
        stop = ["정지", "멈춰"]
        "#,
    )
    .unwrap()
}

#[test]
fn right_gives_the_command_frame_right() {
    let v = Vocabulary::english();
    v.validate().unwrap();
    assert_eq!(v.classify("go right"), Ok(Command::Right));
    assert_eq!(Command::Right.direction(), Some([0.0, 1.0]));
    assert_eq!(v.classify("Left!").unwrap().direction(), Some([0.0, -1.0]));
    assert_eq!(
        v.classify("go forward").unwrap().direction(),
        Some([1.0, 0.0])
    );
    assert_eq!(v.classify("back").unwrap().direction(), Some([-1.0, 0.0]));
}

#[test]
fn carrier_phrases_politeness_and_repetition_are_commands() {
    let v = Vocabulary::english();
    for (said, meant) in [
        ("go to the left", Command::Left),
        ("left please", Command::Left),
        ("okay, to your right", Command::Right),
        ("go right, go right", Command::Right),
        ("a bit left", Command::Left),
        ("keep going straight please", Command::Straight),
        ("come back now", Command::Back),
        ("a little to the left", Command::Left),
        ("right a bit please", Command::Right),
        ("slightly left", Command::Left),
        ("go forwards", Command::Straight),
        ("back up", Command::Back),
        ("turn around", Command::Back),
    ] {
        assert_eq!(v.classify(said), Ok(meant), "{said}");
    }
    // Asking, not ordering; a carrier verb with "to the"; the amount after.
    for (said, meant) in [
        ("can you go left", Command::Left),
        ("could you go back please", Command::Back),
        ("hey, just go straight", Command::Straight),
        ("move to the right", Command::Right),
        ("turn to your left", Command::Left),
        ("go left a little", Command::Left),
        ("no, right", Command::Right),
        ("would you move ahead", Command::Straight),
    ] {
        assert_eq!(v.classify(said), Ok(meant), "{said}");
    }
    // The fillers make no command of a sentence that uses the words otherwise.
    assert_eq!(
        v.classify("you left the door open"),
        Err(NotACommand::OutOfPlace("left".into()))
    );
    assert_eq!(
        v.classify("can you tell me the way back"),
        Err(NotACommand::OutOfPlace("back".into()))
    );
    assert_eq!(
        v.classify("go right, no, left"),
        Err(NotACommand::Ambiguous(Command::Right, Command::Left))
    );
    assert_eq!(v.classify("no, no"), Err(NotACommand::NoCommandWord));
    // "Turn" is no command by itself (it turns left, right or around).
    assert_eq!(
        v.classify("turn on the lights"),
        Err(NotACommand::UnknownWord("lights".into()))
    );
    // Nor is "up" ("back up"): the hint steers in the plane, not in height.
    assert_eq!(v.classify("go up"), Err(NotACommand::NoCommandWord));
}

#[test]
fn a_command_word_out_of_a_phrase_is_no_command() {
    let v = Vocabulary::english();
    assert_eq!(
        v.classify("all right then"),
        Err(NotACommand::OutOfPlace("right".into()))
    );
    assert_eq!(
        v.classify("I left my keys"),
        Err(NotACommand::OutOfPlace("left".into()))
    );
    assert_eq!(
        v.classify("where is it going"),
        Err(NotACommand::UnknownWord("where".into()))
    );
    assert_eq!(v.classify("okay"), Err(NotACommand::NoCommandWord));
    assert_eq!(
        v.classify("turn on the lights"),
        Err(NotACommand::UnknownWord("lights".into()))
    );
    assert_eq!(
        v.classify("go banana"),
        Err(NotACommand::UnknownWord("banana".into()))
    );
    assert_eq!(v.classify("  "), Err(NotACommand::Empty));
    assert_eq!(
        v.classify("left right"),
        Err(NotACommand::Ambiguous(Command::Right, Command::Left))
    );
    assert_eq!(
        v.classify("[unk]"),
        Err(NotACommand::UnknownWord("[unk]".into()))
    );
    assert_eq!(
        v.classify("[unk] left"),
        Err(NotACommand::OutOfPlace("left".into()))
    );
}

#[test]
fn stop_anywhere_is_a_stop_and_never_a_direction() {
    let v = Vocabulary::english();
    assert_eq!(v.classify("stop"), Ok(Command::Stop));
    assert_eq!(Command::Stop.direction(), None);
    for said in [
        "stop stop",
        "please stop",
        "okay stop",
        "stop right there",
        "go left stop",
        "what stop",
    ] {
        assert_eq!(v.classify(said), Ok(Command::Stop), "{said}");
    }
}

#[test]
fn korean_vocabulary_from_toml() {
    let v = korean();
    v.validate().unwrap();
    assert_eq!(v.classify("오른쪽"), Ok(Command::Right));
    assert_eq!(v.classify("왼쪽 으로 좀"), Ok(Command::Left));
    assert_eq!(v.classify("정지"), Ok(Command::Stop));
    assert!(v.classify("안녕하세요").is_err());
    assert!(v.classify("왼쪽 다리").is_err());
}

#[test]
fn an_unknown_vocabulary_key_is_refused() {
    let e = hint_runtime::parse_toml::<Vocabulary>(
        "language = \"en\"\nfilers = []\n[commands]\nleft = [\"left\"]",
    )
    .unwrap_err();
    assert!(e.contains("filers"), "{e}");
    let e =
        hint_runtime::parse_toml::<Vocabulary>("language = \"en\"\n[commands]\nupward = [\"up\"]")
            .unwrap_err();
    assert!(e.contains("upward"), "{e}");
}

#[test]
fn a_phrase_with_two_meanings_or_no_word_of_its_own_is_refused() {
    let mut v = Vocabulary::english();
    v.commands
        .get_mut(&Command::Back)
        .unwrap()
        .push("go right".into());
    assert!(v.validate().unwrap_err().contains("go right"));
    let mut v = Vocabulary::english();
    v.commands
        .get_mut(&Command::Back)
        .unwrap()
        .push("go to the".into());
    assert!(v.validate().unwrap_err().contains("no word of its own"));
    let mut v = Vocabulary::english();
    v.fillers.push("left".into());
    assert!(v.validate().unwrap_err().contains("left"));
}

fn three_blimps() -> Vocabulary {
    let mut v = Vocabulary::english();
    let names = [
        ("one", vec!["one".to_string()]),
        ("two", vec!["two".into(), "blue".into()]),
        ("three", vec!["three".into()]),
    ];
    v.name_blimps(names.iter().map(|(id, w)| (*id, w.as_slice())));
    v.validate().unwrap();
    v
}

#[test]
fn a_leading_name_addresses_a_blimp() {
    let v = three_blimps();
    let u = v.parse("Two, go left").unwrap();
    assert_eq!(
        (u.addressee.as_deref(), u.command),
        (Some("two"), Command::Left)
    );
    assert_eq!(
        v.parse("blue right").unwrap().addressee.as_deref(),
        Some("two")
    );
    assert_eq!(v.parse("go left").unwrap().addressee, None);
    assert_eq!(v.classify("three stop"), Ok(Command::Stop));
    // A name elsewhere, or a name alone, is not a command.
    assert_eq!(
        v.parse("go left two"),
        Err(NotACommand::OutOfPlace("left".into()))
    );
    assert_eq!(v.parse("two"), Err(NotACommand::NoCommandWord));
    assert!(v.phrases().contains(&"two go right".to_string()));
    assert!(
        v.jsgf().contains("[one | three | two | blue] ("),
        "{}",
        v.jsgf()
    );
}

#[test]
fn a_blimp_name_that_is_a_phrase_word_or_names_two_blimps_is_refused() {
    let mut v = Vocabulary::english();
    v.blimps.insert("one".into(), vec!["left".into()]);
    assert!(v.validate().unwrap_err().contains("left"));
    let mut v = Vocabulary::english();
    v.blimps.insert("one".into(), vec!["uno".into()]);
    v.blimps.insert("two".into(), vec!["uno".into()]);
    assert!(v.validate().unwrap_err().contains("both"));
    let mut v = Vocabulary::english();
    v.blimps.insert("Not An Id".into(), vec!["x".into()]);
    assert!(v.validate().is_err());
}

#[test]
fn the_grammar_holds_every_phrase() {
    let v = Vocabulary::english();
    assert!(v.phrases().contains(&"go straight".to_string()));
    assert!(v.phrases().contains(&"stop".to_string()));
    let g = v.jsgf();
    assert!(g.contains("public <command> = ("), "{g}");
    assert!(g.contains("| go to the left |"), "{g}");
    assert!(v.command_words().contains("left"));
    assert!(!v.command_words().contains("go"));
}

#[test]
fn a_carrier_phrase_leads_a_sentence_of_where_and_how_far() {
    let v = Vocabulary::english();
    let lead = |t: &str| v.leading_command(t).map(|(c, _)| c);
    assert_eq!(lead("Go forward ten meters."), Some(Command::Straight));
    assert_eq!(lead("turn left at the door"), Some(Command::Left));
    assert_eq!(lead("please go back to the desk"), Some(Command::Back));
    assert_eq!(
        v.leading_command("Go to the left of the chair").unwrap().1,
        "go to the left"
    );
}

#[test]
fn one_word_or_a_second_command_word_leads_nothing() {
    let v = Vocabulary::english();
    for t in [
        "right now I am busy",
        "go right no left",
        "I left my keys",
        "all right then",
        "go ahead and sit down",
        "turn on the lights",
        "stop the music",
        "go left",
    ] {
        assert_eq!(v.leading_command(t), None, "{t}");
    }
}
