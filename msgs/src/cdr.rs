//! CDR as ROS 2 puts it on the wire and in bags: a 4-byte encapsulation header, then little-endian plain CDR.

use byteorder::LittleEndian;
use serde::{Serialize, de::DeserializeOwned};

/// CDR_LE encapsulation (representation id 0x0001, options 0).
const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    #[error("CDR payload of {0} bytes is shorter than its 4-byte encapsulation header")]
    TooShort(usize),
    #[error(
        "CDR encapsulation {0:#06x} is not CDR_LE (0x0001); only little-endian plain CDR is supported"
    )]
    Encapsulation(u16),
    #[error("CDR does not decode as {type_name}: {source}")]
    Decode {
        type_name: &'static str,
        source: cdr_encoding::Error,
    },
    #[error("CDR encoding failed: {0}")]
    Encode(#[from] cdr_encoding::Error),
}

/// Encodes a message the way rmw and rosbag2 do.
pub fn to_cdr<T: Serialize>(msg: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = CDR_LE_HEADER.to_vec();
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut out, msg)?;
    Ok(out)
}

/// Decodes a CDR payload with its encapsulation header.
pub fn from_cdr<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    if bytes.len() < CDR_LE_HEADER.len() {
        return Err(CdrError::TooShort(bytes.len()));
    }
    let representation = u16::from_be_bytes([bytes[0], bytes[1]]);
    if representation != 0x0001 {
        return Err(CdrError::Encapsulation(representation));
    }
    cdr_encoding::from_bytes::<T, LittleEndian>(&bytes[4..])
        .map(|(msg, _)| msg)
        .map_err(|source| CdrError::Decode {
            type_name: std::any::type_name::<T>(),
            source,
        })
}
