//! The robot's questions and the person's answers: "do you mean the door or
//! the window?" from `hint-filter`, said by `hint-speak`, answered by a
//! goal's name (spoken, typed, or the simulated participant's).

use crate::error::in_range;
use crate::message::impl_header_access;
use crate::{
    BlimpId, BlimpName, CapacityError, FixedText, Header, HintSource, InvalidMessage, Label,
    Message,
};
use iceoryx2::prelude::ZeroCopySend;

/// Bytes of what `hint-speak` said: a question with two goal names of a
/// [`Label`] each and the asking blimp's name fits with room to spare.
pub const SPOKEN_CAPACITY: usize = 160;

/// "first or second?": the two goals a blimp's filter hesitates between,
/// the more probable first, by their scene names (so a speaker or a person
/// needs no scene file) and their indices (for a process that has one).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Question.v1")]
pub struct Question {
    pub header: Header,
    /// Per filter instance, from 1; an answer names it in `question_id`.
    pub question_id: u64,
    /// The filter's step after which it asked.
    pub step: u64,
    /// Goal indices into the asking filter's scene.
    pub first: u32,
    pub second: u32,
    /// Their posteriors when it asked, in [0, 1].
    pub p_first: f32,
    pub p_second: f32,
    pub first_name: Label,
    pub second_name: Label,
    /// The blimp that asks (its id); an answer is addressed back to it.
    pub blimp: BlimpName,
}
const _: () = assert!(core::mem::size_of::<Question>() == 32 + 8 + 8 + 8 + 8 + 40 + 40 + 24);

/// One goal of a question: its index, its scene name, its posterior.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate<'a> {
    pub index: u32,
    pub name: &'a str,
    pub posterior: f32,
}

impl Question {
    pub fn new(
        question_id: u64,
        step: u64,
        blimp: &BlimpId,
        first: Candidate<'_>,
        second: Candidate<'_>,
    ) -> Result<Self, CapacityError> {
        Ok(Self {
            header: Header::default(),
            question_id,
            step,
            first: first.index,
            second: second.index,
            p_first: first.posterior,
            p_second: second.posterior,
            first_name: Label::new("question's first goal", first.name)?,
            second_name: Label::new("question's second goal", second.name)?,
            blimp: blimp.to_name(),
        })
    }

    /// The question as a person hears it: "Do you mean the door or the window?"
    /// (a lab of several blimps hears which one asks: "two: do you mean ...").
    pub fn text(&self) -> String {
        let first = self.first_name.as_str().unwrap_or("?");
        let second = self.second_name.as_str().unwrap_or("?");
        let blimp = self.blimp.as_str().unwrap_or("");
        if blimp.is_empty() || blimp == crate::DEFAULT_BLIMP {
            format!("Do you mean the {first} or the {second}?")
        } else {
            format!("{blimp}: do you mean the {first} or the {second}?")
        }
    }
}

impl Message for Question {
    impl_header_access!("Question");

    fn validate(&self) -> Result<(), InvalidMessage> {
        in_range("question p_first", self.p_first as f64, 0.0, 1.0)?;
        in_range("question p_second", self.p_second as f64, 0.0, 1.0)?;
        if self.first == self.second {
            return Err(InvalidMessage::Inconsistent {
                field: "question goals",
                why: "a question between a goal and itself",
            });
        }
        if self.first_name.as_str()?.is_empty() || self.second_name.as_str()?.is_empty() {
            return Err(InvalidMessage::Inconsistent {
                field: "question goal names",
                why: "a goal without a name",
            });
        }
        self.blimp.validate()?;
        Ok(())
    }
}

/// "The window": a goal named by a person, by its scene name, as an answer
/// to a [`Question`] (`question_id`) or unprompted (0). `hint-filter` takes
/// it as evidence through the named-goal likelihood when it is addressed to
/// its blimp, or unaddressed while its own question is open.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.NamedGoal.v1")]
pub struct NamedGoal {
    pub header: Header,
    /// Unique per producer instance, from 1: (publisher id, answer_id) is
    /// what the filter deduplicates on.
    pub answer_id: u64,
    /// The question this answers; 0 if none was asked.
    pub question_id: u64,
    /// The goal's scene name as heard ("window").
    pub name: Label,
    /// Who heard it: "typed", "participant", "vosk-en".
    pub decoder: Label,
    /// The recognizer's confidence in [0, 1]; 1 for typed names.
    pub confidence: f32,
    /// A [`HintSource`] code.
    pub source: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 3],
    /// The blimp it is for; empty: whichever asked.
    pub addressee: BlimpName,
}
const _: () = assert!(core::mem::size_of::<NamedGoal>() == 32 + 8 + 8 + 40 + 40 + 8 + 24);

impl NamedGoal {
    pub fn new(
        source: HintSource,
        decoder: Label,
        answer_id: u64,
        name: &str,
        confidence: f32,
    ) -> Result<Self, CapacityError> {
        if name.is_empty() {
            return Err(CapacityError::Empty { what: "goal name" });
        }
        Ok(Self {
            header: Header::default(),
            answer_id,
            question_id: 0,
            name: Label::new("goal name", name)?,
            decoder,
            confidence,
            source: source as u8,
            _reserved: [0; 3],
            addressee: BlimpName::empty(),
        })
    }

    /// The answer to `question`, addressed to the blimp that asked.
    pub fn answering(mut self, question: &Question) -> Self {
        self.question_id = question.question_id;
        self.addressee = question.blimp;
        self
    }

    pub fn addressed_to(mut self, blimp: &BlimpId) -> Self {
        self.addressee = blimp.to_name();
        self
    }

    pub fn source(&self) -> Result<HintSource, InvalidMessage> {
        HintSource::from_code(self.source)
    }
}

impl Message for NamedGoal {
    impl_header_access!("NamedGoal");

    fn validate(&self) -> Result<(), InvalidMessage> {
        self.source()?;
        in_range("named goal confidence", self.confidence as f64, 0.0, 1.0)?;
        if self.name.as_str()?.is_empty() {
            return Err(InvalidMessage::Inconsistent {
                field: "named goal",
                why: "no name",
            });
        }
        self.decoder.validate()?;
        self.addressee.validate()?;
        Ok(())
    }
}

/// What `hint-speak` said (or, without audio, would have said), for the
/// monitor and the recorder.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Spoken.v1")]
pub struct Spoken {
    pub header: Header,
    /// The question said.
    pub question_id: u64,
    /// "espeak-ng", "log".
    pub engine: Label,
    pub text: FixedText<SPOKEN_CAPACITY>,
    /// 1 if it went to a loudspeaker or a sound file, 0 if only logged.
    pub audible: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 7],
}

impl Spoken {
    pub fn new(
        question_id: u64,
        engine: Label,
        text: &str,
        audible: bool,
    ) -> Result<Self, CapacityError> {
        Ok(Self {
            header: Header::default(),
            question_id,
            engine,
            text: FixedText::new("spoken text", text)?,
            audible: audible as u8,
            _reserved: [0; 7],
        })
    }
}

impl Message for Spoken {
    impl_header_access!("Spoken");

    fn validate(&self) -> Result<(), InvalidMessage> {
        crate::error::flag("spoken audible flag", self.audible)?;
        self.engine.validate()?;
        self.text.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn door_or_window(blimp: &str) -> Question {
        let c = |index, name, posterior| Candidate {
            index,
            name,
            posterior,
        };
        Question::new(
            3,
            7,
            &BlimpId::new(blimp).unwrap(),
            c(2, "door", 0.4),
            c(5, "window", 0.35),
        )
        .unwrap()
    }

    #[test]
    fn a_question_reads_as_the_robot_says_it_naming_the_blimp_only_among_several() {
        let q = door_or_window("one");
        assert!(q.is_valid());
        assert_eq!(q.text(), "Do you mean the door or the window?");
        assert_eq!(
            door_or_window("two").text(),
            "two: do you mean the door or the window?"
        );
    }

    #[test]
    fn a_question_between_one_goal_or_with_a_bad_posterior_is_invalid() {
        let mut q = door_or_window("one");
        q.second = q.first;
        assert!(!q.is_valid());
        let mut q = door_or_window("one");
        q.p_first = f32::NAN;
        assert!(!q.is_valid());
    }

    #[test]
    fn an_answer_is_addressed_to_the_blimp_that_asked_and_names_its_question() {
        let q = door_or_window("two");
        let decoder = Label::new("decoder", "participant").unwrap();
        let a = NamedGoal::new(HintSource::Voice, decoder, 1, "window", 0.9)
            .unwrap()
            .answering(&q);
        assert!(a.is_valid());
        assert_eq!(a.question_id, 3);
        assert_eq!(a.addressee.as_str().unwrap(), "two");
        assert_eq!(a.name.as_str().unwrap(), "window");
        let mut bad = a;
        bad.source = 9;
        assert!(!bad.is_valid());
        assert!(NamedGoal::new(HintSource::Typed, decoder, 2, "", 1.0).is_err());
    }

    #[test]
    fn what_was_said_fits_a_question_between_two_long_names() {
        let long = "x".repeat(crate::LABEL_CAPACITY);
        let text = format!("blimp-12: do you mean the {long} or the {long}?");
        let engine = Label::new("engine", "espeak-ng").unwrap();
        let s = Spoken::new(1, engine, &text, true).unwrap();
        assert!(s.is_valid());
        assert_eq!(s.text.as_str().unwrap(), text);
    }
}
