//! Serde for arrays longer than serde's built-in 32 (a push increment's
//! 64 samples): written as a list; a shorter list is padded with defaults,
//! a longer one refused.

use serde::de::{Deserialize, Deserializer, Error};
use serde::ser::{Serialize, Serializer};

pub fn serialize<S: Serializer, T: Serialize, const N: usize>(
    array: &[T; N],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.collect_seq(array.iter())
}

pub fn deserialize<'de, D, T, const N: usize>(deserializer: D) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de> + Default + Copy,
{
    let items = Vec::<T>::deserialize(deserializer)?;
    if items.len() > N {
        return Err(D::Error::invalid_length(
            items.len(),
            &"at most the array's capacity",
        ));
    }
    let mut out = [T::default(); N];
    out[..items.len()].copy_from_slice(&items);
    Ok(out)
}
