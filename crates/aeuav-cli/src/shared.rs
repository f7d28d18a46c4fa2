//! What several commands use: the progress bar, a file's packets with its name on their errors,
//! and the observer's IMU as the run loop takes it.

use std::path::Path;

use aeuav_eval::run::PacketStream;
use fsft_core::EventPacket;

/// A byte progress bar on stderr for inputs large enough to take a moment (over 32 MiB: `info`,
/// `convert`, `track`, `annotate --labels` read hundreds of MB a second); hidden when stderr is
/// not a terminal, and under `-q`.
pub fn progress_bar(total_bytes: Option<u64>) -> indicatif::ProgressBar {
    const SHOW_ABOVE_BYTES: u64 = 32 << 20;
    match total_bytes {
        Some(total) if total > SHOW_ABOVE_BYTES => bytes_bar(Some(total)),
        _ => indicatif::ProgressBar::hidden(),
    }
}

/// A byte progress bar on stderr whatever the input's size, for work slow per byte (`render`
/// draws and encodes a frame per packet); a spinner with the bytes read when the size is not
/// known. Hidden when stderr is not a terminal, and under `-q`.
pub fn bytes_bar(total_bytes: Option<u64>) -> indicatif::ProgressBar {
    if crate::ui::get().quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        total_bytes,
        indicatif::ProgressDrawTarget::stderr(),
    );
    let template = if total_bytes.is_some() {
        "{bar:40} {bytes}/{total_bytes} {bytes_per_sec} eta {eta} {msg}"
    } else {
        "{spinner} {bytes} {bytes_per_sec} {msg}"
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// A bar counting `total` units of work (`what`: "runs", "sequences") on stderr, with the
/// item in hand as its message; hidden when stderr is not a terminal, and under `-q`.
pub fn count_bar(total: usize, what: &str) -> indicatif::ProgressBar {
    if crate::ui::get().quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let template = format!("{{bar:40}} {{pos}}/{{len}} {what} {{elapsed}} eta {{eta}} {{msg}}");
    bar.set_style(
        indicatif::ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// The packets of a file, each read error naming it once (aeuav-io's `in FILE`, added here only
/// where the reader has not).
pub struct FilePackets<'a, P> {
    /// The packetizer.
    pub packets: &'a mut P,
    /// The file it reads.
    pub path: &'a Path,
}

impl<P> PacketStream for FilePackets<'_, P>
where
    P: PacketStream<Error = aeuav_io::Error>,
{
    type Error = anyhow::Error;

    fn next_packet(&mut self) -> anyhow::Result<Option<EventPacket<'_>>> {
        let path = self.path;
        self.packets
            .next_packet()
            .map_err(|e| e.in_file(path).into())
    }

    fn bytes_read(&self) -> Option<u64> {
        self.packets.bytes_read()
    }
}
