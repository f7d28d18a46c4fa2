//! What several commands use: the progress bar, a file's packets with its name on their errors,
//! and the observer's IMU as the run loop takes it.

use std::path::Path;

use aeuav_eval::run::PacketStream;
use anyhow::Context;
use fsft_core::EventPacket;

/// A byte progress bar on stderr for inputs large enough to take a moment; hidden when stderr is
/// not a terminal.
pub fn progress_bar(total_bytes: Option<u64>) -> indicatif::ProgressBar {
    const SHOW_ABOVE_BYTES: u64 = 32 << 20;
    match total_bytes {
        Some(total) if total > SHOW_ABOVE_BYTES => {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(total),
                indicatif::ProgressDrawTarget::stderr(),
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {bytes}/{total_bytes} {bytes_per_sec} eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        }
        _ => indicatif::ProgressBar::hidden(),
    }
}

/// The packets of a file, each read error saying `reading FILE`.
pub struct FilePackets<'a, P> {
    /// The packetizer.
    pub packets: &'a mut P,
    /// The file it reads.
    pub path: &'a Path,
}

impl<P> PacketStream for FilePackets<'_, P>
where
    P: PacketStream,
    P::Error: std::error::Error + Send + Sync + 'static,
{
    type Error = anyhow::Error;

    fn next_packet(&mut self) -> anyhow::Result<Option<EventPacket<'_>>> {
        let path = self.path;
        self.packets
            .next_packet()
            .with_context(|| format!("reading {}", path.display()))
    }

    fn bytes_read(&self) -> Option<u64> {
        self.packets.bytes_read()
    }
}
