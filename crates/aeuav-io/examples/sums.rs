fn main() {
    for path in std::env::args().skip(1) {
        let mut src = aeuav_io::open(&path, &Default::default()).unwrap();
        let mut ev = fsft_core::EventBuffer::default();
        let mut tr = Vec::new();
        let (mut n, mut st, mut sx, mut sy, mut on) = (0u64, 0i128, 0u64, 0u64, 0u64);
        let t0 = std::time::Instant::now();
        loop {
            match src.read_chunk(&mut ev, &mut tr) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    println!("ERR {e}");
                    break;
                }
            }
            n += ev.len() as u64;
            for i in 0..ev.len() {
                st += ev.timestamp_micros[i] as i128;
                sx += ev.x[i] as u64;
                sy += ev.y[i] as u64;
                on += ev.polarity[i] as u64;
            }
            ev.clear();
        }
        println!(
            "{path}: {:?} n={n} sum_t={st} sum_x={sx} sum_y={sy} on={on} triggers={} {:?}",
            src.info().geometry,
            tr.len(),
            t0.elapsed()
        );
    }
}
