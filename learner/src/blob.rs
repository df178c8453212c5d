//! The policy weight blob that the learner publishes and actors import: `proto`'s 32-byte
//! `PolicyBlobHeader` (magic, version counter, layout hash, parameter count), then the
//! actor's parameters as little-endian `f32` in the order `l1.weight [h, obs], l1.bias,
//! l2.weight [h, h], l2.bias, l3.weight [3, h], l3.bias` (weights output-major).

pub use proto::weight_blob::{BLOB_HEADER_LEN, PolicyBlobHeader};

use crate::error::{BlobError, LayoutId};
use crate::layout::policy_len;
use crate::sac::SacAgent;

/// Reads the header (checks the magic and the minimum length only).
pub fn decode_header(bytes: &[u8]) -> Result<PolicyBlobHeader, BlobError> {
    Ok(PolicyBlobHeader::read(bytes)?)
}

/// Checks a blob against a policy shape and returns its header and the parameter bytes.
pub(crate) fn check_blob<'a>(
    bytes: &'a [u8],
    id: &LayoutId,
    expected: usize,
) -> Result<(PolicyBlobHeader, &'a [u8]), BlobError> {
    let h = decode_header(bytes)?;
    if h.layout_hash != id.hash {
        return Err(BlobError::LayoutMismatch {
            expected: id.clone(),
            found: h.layout_hash,
        });
    }
    let in_header = usize::try_from(h.param_count).unwrap_or(usize::MAX);
    let payload = &bytes[BLOB_HEADER_LEN..];
    if in_header != expected || payload.len() != 4 * expected {
        let found = if in_header == expected {
            payload.len() / 4
        } else {
            in_header
        };
        return Err(BlobError::Length { expected, found });
    }
    Ok((h, payload))
}

impl SacAgent {
    /// Writes the current policy as a blob into `out` (cleared first; its allocation is
    /// reused, so publishing at a fixed shape allocates once).
    pub fn export_policy(&self, version: u64, out: &mut Vec<u8>) {
        let l = self.layout();
        let n = policy_len(l.obs, l.hidden);
        out.clear();
        out.reserve(BLOB_HEADER_LEN + 4 * n);
        PolicyBlobHeader {
            version,
            layout_hash: l.policy.hash,
            param_count: n as u64,
        }
        .write(out);
        let s = self.state();
        let a = &l.actor;
        for x in s.params[a.w1..a.w1 + l.w1_len]
            .iter()
            .chain(&s.params[a.b1..a.b1 + l.rest])
        {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
}

impl SacAgent {
    /// Writes the two online critics as one blob into `out` (the policy blob's header with
    /// the critic pair's layout hash, then `q1` and `q2`, each in the policy's tensor order);
    /// read it with [`crate::InferenceCritic`]. Reuses `out`'s allocation.
    pub fn export_critics(&self, version: u64, out: &mut Vec<u8>) {
        let l = self.layout();
        let n = 2 * policy_len(l.obs, l.hidden);
        out.clear();
        out.reserve(BLOB_HEADER_LEN + 4 * n);
        PolicyBlobHeader {
            version,
            layout_hash: l.critic.hash,
            param_count: n as u64,
        }
        .write(out);
        let s = self.state();
        for q in [&l.q1, &l.q2] {
            for x in s.params[q.w1..q.w1 + l.w1_len]
                .iter()
                .chain(&s.params[q.b1..q.b1 + l.rest])
            {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::policy_id;

    #[test]
    fn header_errors() {
        use proto::BlobHeaderError;
        assert_eq!(
            decode_header(&[0; 4]),
            Err(BlobError::Header(BlobHeaderError::TooShort { got: 4 }))
        );
        assert!(matches!(
            decode_header(&[0; 40]),
            Err(BlobError::Header(BlobHeaderError::Magic { .. }))
        ));
        let mut b = Vec::new();
        PolicyBlobHeader {
            version: 7,
            layout_hash: policy_id(2, 3).hash,
            param_count: policy_len(2, 3) as u64,
        }
        .write(&mut b);
        b.extend(std::iter::repeat_n(0u8, 4 * policy_len(2, 3)));
        assert_eq!(decode_header(&b).map(|h| h.version), Ok(7));
        assert!(check_blob(&b, &policy_id(2, 3), policy_len(2, 3)).is_ok());
        assert!(matches!(
            check_blob(&b, &policy_id(3, 3), policy_len(3, 3)),
            Err(BlobError::LayoutMismatch { .. })
        ));
        b.truncate(b.len() - 4);
        assert_eq!(
            check_blob(&b, &policy_id(2, 3), policy_len(2, 3)).map(|_| ()),
            Err(BlobError::Length {
                expected: policy_len(2, 3),
                found: policy_len(2, 3) - 1
            })
        );
    }
}
