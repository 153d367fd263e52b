//! Recording: every published message into an MCAP file, as `ros2 bag record` writes one (CDR
//! messages with their 4-byte encapsulation header, `ros2msg` schemas named `pkg/msg/Type`,
//! profile `ros2`), readable by `ros2 bag`, Foxglove and the `mcap` Python library.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::error::{Result, Ros2Error};
use super::msg::RosMessage;

/// The CDR encapsulation header of little-endian plain CDR (what DDS puts on the wire too).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A message as CDR, encapsulation header first.
pub fn encode_cdr<M: RosMessage>(message: &M) -> Result<Vec<u8>> {
    let body =
        ros2_client::dds::rustdds::cdr_encoding::to_vec::<M, byteorder::LittleEndian>(message)
            .map_err(|e| Ros2Error::Encode {
                type_name: M::FULL_NAME.into(),
                problem: e.to_string(),
            })?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&body);
    Ok(out)
}

/// An open MCAP recording.
pub struct Recorder {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    sequence: u32,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("sequence", &self.sequence)
            .finish()
    }
}

impl Recorder {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<Recorder> {
        let fail = |e: &dyn std::fmt::Display| Ros2Error::Record {
            path: path.display().to_string(),
            problem: e.to_string(),
        };
        let mut file = crate::output::create(path).map_err(|e| fail(&e))?;
        // The MCAP writer seeks back over what it wrote: a pipe fails here, not mid-run.
        std::io::Seek::stream_position(&mut file)
            .map_err(|e| fail(&format!("{e} (an MCAP recording needs a seekable file)")))?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("khepera ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| fail(&e))?;
        Ok(Recorder {
            path: path.to_path_buf(),
            writer,
            sequence: 0,
        })
    }

    fn fail(&self, e: impl std::fmt::Display) -> Ros2Error {
        Ros2Error::Record {
            path: self.path.display().to_string(),
            problem: e.to_string(),
        }
    }

    /// The channel of `topic` (an absolute ROS name such as `/k1/odom`) carrying `M`.
    pub fn channel<M: RosMessage>(&mut self, topic: &str) -> Result<u16> {
        let name = format!("{}/msg/{}", M::PACKAGE, M::NAME);
        let schema = self
            .writer
            .add_schema(&name, "ros2msg", M::schema().as_bytes())
            .map_err(|e| self.fail(e))?;
        self.writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())
            .map_err(|e| self.fail(e))
    }

    /// Writes one CDR message (with its header) on `channel`, stamped `time_ns` (log and
    /// publish time).
    pub fn write(&mut self, channel: u16, time_ns: u64, cdr: &[u8]) -> Result<()> {
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, cdr)
            .map_err(|e| self.fail(e))
    }

    /// Writes the summary and closes the file; returns how many messages it holds.
    pub fn finish(mut self) -> Result<u32> {
        self.writer.finish().map_err(|e| self.fail(e))?;
        Ok(self.sequence)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::msg::{Header, Time, Twist, Vector3};

    #[test]
    fn cdr_has_the_encapsulation_header_and_aligned_fields() {
        let h = Header::new(Time { sec: 1, nanosec: 2 }, "odom");
        let bytes = encode_cdr(&h).unwrap();
        let mut want = vec![0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 5, 0, 0, 0];
        want.extend_from_slice(b"odom\0");
        assert_eq!(bytes, want);
        // Twist: six float64, no padding needed after the header (offsets from the body start).
        let t = Twist {
            linear: Vector3 {
                x: 1.0,
                y: 0.0,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: -1.0,
            },
        };
        let bytes = encode_cdr(&t).unwrap();
        assert_eq!(bytes.len(), 4 + 48);
        assert_eq!(&bytes[4..12], &1.0f64.to_le_bytes());
        assert_eq!(&bytes[44..52], &(-1.0f64).to_le_bytes());
    }

    #[test]
    fn a_recording_reads_back_with_its_channels_and_schemas() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.mcap");
        let mut r = Recorder::create(&path).unwrap();
        let ch = r.channel::<Header>("/k1/header").unwrap();
        let cdr = encode_cdr(&Header::new(Time::default(), "x")).unwrap();
        r.write(ch, 5, &cdr).unwrap();
        r.write(ch, 6, &cdr).unwrap();
        assert_eq!(r.finish().unwrap(), 2);
        let bytes = std::fs::read(&path).unwrap();
        let messages: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .collect::<std::result::Result<_, _>>()
            .unwrap();
        assert_eq!(messages.len(), 2);
        let m = &messages[1];
        assert_eq!(m.channel.topic, "/k1/header");
        assert_eq!(m.channel.message_encoding, "cdr");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, "std_msgs/msg/Header");
        assert_eq!(schema.encoding, "ros2msg");
        assert!(String::from_utf8_lossy(&schema.data).contains("MSG: builtin_interfaces/Time"));
        assert_eq!(m.log_time, 6);
        assert_eq!(&m.data[..], &cdr[..]);
    }
}
