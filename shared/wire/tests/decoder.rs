//! The decoder against docs/protocol.md: its test vectors, each reader rule, and properties over
//! generated streams (garbage, corruption, chunking, removed frames, random bytes).

#![allow(clippy::unwrap_used, clippy::panic, missing_docs)] // test code

use ins_wire::frame::{
    self, BoardInfo, FLAG_CLOCK_RESYNC, FLAG_FIRST_AFTER_RESET, Frame, MAX_CHANNELS, Sample,
    TYPE_BOARD_INFO, TYPE_SAMPLE, encode_raw, encode_to_vec,
};
use ins_wire::{Decoder, DecoderCounters, Event, MalformedReason, Rejection};
use proptest::prelude::*;

const BOARD_INFO_VECTOR: &str = "a5 5a 01 02 14 00 00 00 00 00 2b 0a 02 01 10 04 24 f4 00 00 00 00 a0 38 00 00 00 00 ee ff c0 00 f9 f4 d2 bf";
const SAMPLE_VECTOR: &str = "a5 5a 01 01 1e 00 01 00 00 00 1f 22 24 f4 00 00 00 00 00 00 00 00 00 00 04 00 00 80 00 00 00 40 00 00 40 9c 00 00 66 66 00 00 e6 0c f9 50";

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

fn info(seq: u32, n: u8) -> BoardInfo {
    BoardInfo {
        seq,
        fw: 0x0102,
        adc_bits: 16,
        n,
        period_us: 62_500,
        lsb_volts: 5.0 / 65_536.0,
        zero_volts: 0.0,
        serial: 0x00C0_FFEE,
    }
}

fn sample(seq: u32, t_us: u64, n: u8, flags: u16) -> Sample {
    let mut codes = [0; MAX_CHANNELS];
    for (i, c) in codes.iter_mut().take(usize::from(n)).enumerate() {
        *c = (seq as i32).wrapping_mul(31).wrapping_add(i as i32 * 977) & 0xFFFF;
    }
    Sample {
        seq,
        t_us,
        flags,
        saturated: 0,
        invalid: 0,
        n,
        codes,
    }
}

fn bytes_of(frames: &[Frame]) -> Vec<u8> {
    frames
        .iter()
        .flat_map(|f| encode_to_vec(f).unwrap())
        .collect()
}

fn decode_chunks(chunks: &[&[u8]]) -> (Vec<Event>, DecoderCounters) {
    let mut decoder = Decoder::new();
    let mut events = Vec::new();
    for chunk in chunks {
        decoder.feed(chunk, |e| events.push(e));
    }
    decoder.finish(|e| events.push(e));
    (events, *decoder.counters())
}

fn decode(bytes: &[u8]) -> (Vec<Event>, DecoderCounters) {
    decode_chunks(&[bytes])
}

fn frames_of(events: &[Event]) -> Vec<Frame> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Frame { frame, .. } => Some(*frame),
            _ => None,
        })
        .collect()
}

fn rejections(events: &[Event]) -> Vec<Rejection> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Rejected { rejection, .. } => Some(*rejection),
            _ => None,
        })
        .collect()
}

/// A board's output from `first_seq`: BOARD_INFO, then samples with a BOARD_INFO every 16.
fn board_stream(first_seq: u32, count: u32, n: u8) -> Vec<Frame> {
    (0..count)
        .map(|i| {
            let seq = first_seq.wrapping_add(i);
            if i % 16 == 0 {
                Frame::BoardInfo(info(seq, n))
            } else {
                Frame::Sample(sample(seq, 62_500 * u64::from(i), n, 0))
            }
        })
        .collect()
}

#[test]
fn decodes_the_protocol_test_vectors() {
    let mut bytes = hex(BOARD_INFO_VECTOR);
    bytes.extend(hex(SAMPLE_VECTOR));
    let (events, c) = decode(&bytes);
    let frames = frames_of(&events);
    assert_eq!(frames.len(), 2);
    let Frame::BoardInfo(b) = frames[0] else {
        panic!("first vector is a BOARD_INFO")
    };
    assert_eq!(b, info(0, 4));
    let Frame::Sample(s) = frames[1] else {
        panic!("second vector is a SAMPLE")
    };
    assert_eq!(
        (s.seq, s.t_us, s.flags, s.saturated, s.n),
        (1, 62_500, 0, 0, 4)
    );
    assert_eq!(s.channel_codes(), &[32_768, 16_384, 40_000, 26_214]);
    assert_eq!(b.volts(s.codes[0]), 2.5);
    assert_eq!(
        c,
        DecoderCounters {
            bytes: bytes.len() as u64,
            frames: 2,
            sample_frames: 1,
            board_info_frames: 1,
            ..Default::default()
        }
    );
    assert_eq!(
        events[1],
        Event::Frame {
            offset: 36,
            frame: frames[1]
        }
    );
}

#[test]
fn joining_mid_frame_discards_only_the_partial_frame() {
    let bytes = bytes_of(&board_stream(0, 5, 4));
    let (events, c) = decode(&bytes[7..]);
    assert_eq!(frames_of(&events).len(), 4);
    assert_eq!(c.bytes_discarded, 36 - 7);
    assert_eq!(
        c.lost_frames, 0,
        "the frames before joining are not known lost"
    );
    assert_eq!(c.board_resets, 0);
}

#[test]
fn a_bad_header_never_skips_the_length_it_claims() {
    // A header whose CRC holds, claiming 240 bytes, followed by good frames well inside
    // those 240 bytes; its frame CRC fails, so the good frames must all come back.
    let mut bytes = vec![0xA5, 0x5A, 1, 1, 240, 0, 9, 0, 0, 0];
    let hcrc = ins_wire::crc::header_crc(&bytes[2..10]);
    bytes.extend(hcrc.to_le_bytes());
    let good = board_stream(0, 6, 4);
    bytes.extend(bytes_of(&good));
    let (events, c) = decode(&bytes);
    assert_eq!(frames_of(&events), good);
    assert_eq!(c.frame_crc_errors, 1);
    assert_eq!(c.bytes_discarded, 12);
}

#[test]
fn header_checks_are_counted_separately() {
    let good = bytes_of(&board_stream(0, 3, 4));
    let mut stream = good.clone();
    // Length 241 with a valid header CRC.
    let mut long = vec![0xA5, 0x5A, 1, 1, 241, 0, 0, 0, 0, 0];
    long.extend(ins_wire::crc::header_crc(&long[2..10]).to_le_bytes());
    stream.extend(&long);
    // Version 2 with a valid header CRC.
    let mut v2 = vec![0xA5, 0x5A, 2, 1, 0, 0, 0, 0, 0, 0];
    v2.extend(ins_wire::crc::header_crc(&v2[2..10]).to_le_bytes());
    stream.extend(&v2);
    // A frame with a flipped payload bit, and one with a flipped header bit.
    let mut bad_payload = encode_to_vec(&Frame::Sample(sample(3, 200_000, 4, 0))).unwrap();
    bad_payload[20] ^= 0x10;
    stream.extend(&bad_payload);
    let mut bad_header = encode_to_vec(&Frame::Sample(sample(4, 262_500, 4, 0))).unwrap();
    bad_header[6] ^= 0x01;
    stream.extend(&bad_header);
    stream.extend(encode_to_vec(&Frame::Sample(sample(5, 325_000, 4, 0))).unwrap());
    let (events, c) = decode(&stream);
    assert_eq!(c.length_errors, 1);
    assert_eq!(c.version_errors, 1);
    assert_eq!(c.frame_crc_errors, 1);
    assert_eq!(c.header_crc_errors, 1);
    assert_eq!(c.sample_frames, 3);
    assert_eq!(c.lost_frames, 2, "seq 3 and 4 never arrived intact");
    assert_eq!(
        c.bytes_discarded,
        (long.len() + v2.len() + bad_payload.len() + bad_header.len()) as u64
    );
    assert!(rejections(&events).contains(&Rejection::Length(241)));
    assert!(rejections(&events).contains(&Rejection::Version(2)));
}

#[test]
fn duplicates_are_dropped_and_gaps_counted() {
    let frames = board_stream(0, 10, 4);
    let mut bytes = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        if i == 4 || i == 5 {
            continue; // lost
        }
        bytes.extend(encode_to_vec(f).unwrap());
        if i == 7 {
            bytes.extend(encode_to_vec(f).unwrap()); // duplicate
        }
    }
    let (events, c) = decode(&bytes);
    assert_eq!(frames_of(&events).len(), 8);
    assert_eq!(c.lost_frames, 2);
    assert_eq!(c.duplicate_frames, 1);
    assert_eq!(c.frames, 9);
    assert!(events.contains(&Event::Lost {
        offset: 36 + 3 * 46, // after frames 0 to 3
        count: 2
    }));
    assert!(rejections(&events).contains(&Rejection::Duplicate { seq: 7 }));
}

#[test]
fn a_seq_wrap_is_not_a_reset() {
    let frames = board_stream(u32::MAX - 3, 8, 4);
    let (events, c) = decode(&bytes_of(&frames));
    assert_eq!(frames_of(&events), frames);
    assert_eq!(c.board_resets, 0);
    assert_eq!(c.lost_frames, 0);
}

#[test]
fn a_reset_counts_once_however_many_signs_appear() {
    let mut frames = board_stream(100, 20, 4);
    // Reset: seq and t_us start again near 0, a BOARD_INFO, flag bit 2 on the first SAMPLE.
    frames.push(Frame::BoardInfo(info(0, 4)));
    frames.push(Frame::Sample(sample(1, 0, 4, FLAG_FIRST_AFTER_RESET)));
    frames.push(Frame::Sample(sample(2, 62_500, 4, 0)));
    let (events, c) = decode(&bytes_of(&frames));
    assert_eq!(c.board_resets, 1);
    assert_eq!(c.lost_frames, 0);
    assert_eq!(
        events
            .iter()
            .filter(|e| matches!(e, Event::Reset { seq: 0, .. }))
            .count(),
        1
    );
}

#[test]
fn a_reset_is_seen_even_when_its_first_frames_are_lost() {
    let mut frames = board_stream(100, 20, 4);
    // BOARD_INFO (seq 0) and the first SAMPLE (seq 1) lost.
    frames.push(Frame::Sample(sample(2, 62_500, 4, 0)));
    frames.push(Frame::Sample(sample(3, 125_000, 4, 0)));
    let (_, c) = decode(&bytes_of(&frames));
    assert_eq!(c.board_resets, 1);
    assert_eq!(c.lost_frames, 2, "seq 0 and 1 of the new epoch");
    // A board that reset after a short epoch: seq goes forward, t_us back.
    let frames = vec![
        Frame::Sample(sample(1, 9_000_000, 4, 0)),
        Frame::Sample(sample(2, 9_062_500, 4, 0)),
        Frame::Sample(sample(5, 62_500, 4, 0)),
    ];
    let (_, c) = decode(&bytes_of(&frames));
    assert_eq!(c.board_resets, 1);
    assert_eq!(c.lost_frames, 5);
}

#[test]
fn start_up_is_not_a_reset() {
    let frames = vec![
        Frame::BoardInfo(info(0, 4)),
        Frame::Sample(sample(1, 0, 4, FLAG_FIRST_AFTER_RESET)),
        Frame::Sample(sample(2, 62_500, 4, 0)),
    ];
    let (_, c) = decode(&bytes_of(&frames));
    assert_eq!(c.board_resets, 0);
    let frames = vec![
        Frame::Sample(sample(1, 0, 4, FLAG_FIRST_AFTER_RESET)),
        Frame::Sample(sample(2, 62_500, 4, 0)),
    ];
    let (_, c) = decode(&bytes_of(&frames));
    assert_eq!(c.board_resets, 0);
}

#[test]
fn a_clock_resync_may_step_time_back_without_a_reset() {
    let frames = vec![
        Frame::Sample(sample(1, 1_000_000, 4, 0)),
        Frame::Sample(sample(2, 999_000, 4, FLAG_CLOCK_RESYNC)),
        Frame::Sample(sample(3, 1_061_500, 4, 0)),
    ];
    let (_, c) = decode(&bytes_of(&frames));
    assert_eq!(c.board_resets, 0);
    let frames = vec![
        Frame::Sample(sample(1, 1_000_000, 4, 0)),
        Frame::Sample(sample(2, 999_000, 4, 0)),
    ];
    let (_, c) = decode(&bytes_of(&frames));
    assert_eq!(c.board_resets, 1);
}

#[test]
fn malformed_frames_are_rejected_but_counted_for_loss() {
    let mut out = [0_u8; frame::MAX_FRAME_LEN];
    let mut bytes = encode_to_vec(&Frame::BoardInfo(info(0, 4))).unwrap();
    let mut push_raw = |bytes: &mut Vec<u8>, t: u8, seq: u32, payload: &[u8]| {
        let len = encode_raw(t, seq, payload, &mut out).unwrap();
        bytes.extend(&out[..len]);
    };
    // Unknown type.
    push_raw(&mut bytes, 0x07, 1, &[1, 2, 3]);
    // SAMPLE with n = 4 but 3 codes.
    let mut p = vec![0_u8; 14 + 12];
    p[12] = 4;
    push_raw(&mut bytes, TYPE_SAMPLE, 2, &p);
    // SAMPLE with n = 0 and n = 17.
    let mut p = vec![0_u8; 14 + 4];
    p[12] = 0;
    push_raw(&mut bytes, TYPE_SAMPLE, 3, &p);
    let mut p = vec![0_u8; 14 + 68];
    p[12] = 17;
    push_raw(&mut bytes, TYPE_SAMPLE, 4, &p);
    // SAMPLE with 5 channels while BOARD_INFO says 4.
    bytes.extend(encode_to_vec(&Frame::Sample(sample(5, 0, 5, 0))).unwrap());
    // BOARD_INFO too short, and with absurd values.
    push_raw(&mut bytes, TYPE_BOARD_INFO, 6, &[0; 19]);
    let absurd = |f: fn(&mut BoardInfo)| {
        let mut b = info(0, 4);
        f(&mut b);
        b
    };
    let absurd_infos = [
        absurd(|b| b.adc_bits = 0),
        absurd(|b| b.adc_bits = 40),
        absurd(|b| b.n = 0),
        absurd(|b| b.period_us = 0),
        absurd(|b| b.lsb_volts = f32::NAN),
        absurd(|b| b.lsb_volts = -1.0),
        absurd(|b| b.lsb_volts = 1.0),
        absurd(|b| b.zero_volts = f32::INFINITY),
    ];
    for (i, b) in absurd_infos.iter().enumerate() {
        let mut b = *b;
        b.seq = 7 + i as u32;
        bytes.extend(encode_to_vec(&Frame::BoardInfo(b)).unwrap());
    }
    let next = 7 + absurd_infos.len() as u32;
    bytes.extend(encode_to_vec(&Frame::Sample(sample(next, 0, 4, 0))).unwrap());
    let (events, c) = decode(&bytes);
    assert_eq!(c.malformed_frames, 6 + absurd_infos.len() as u64);
    assert_eq!(c.lost_frames, 0, "malformed frames still count for seq");
    assert_eq!(c.sample_frames, 1);
    assert_eq!(c.board_info_frames, 1);
    let reasons: Vec<MalformedReason> = rejections(&events)
        .into_iter()
        .filter_map(|r| match r {
            Rejection::Malformed { reason, .. } => Some(reason),
            _ => None,
        })
        .collect();
    assert_eq!(
        &reasons[..9],
        &[
            MalformedReason::UnknownType(7),
            MalformedReason::SampleLength { len: 26 },
            MalformedReason::ChannelCount(0),
            MalformedReason::ChannelCount(17),
            MalformedReason::ChannelsDifferFromBoardInfo { n: 5, board_n: 4 },
            MalformedReason::BoardInfoLength(19),
            MalformedReason::AdcBits(0),
            MalformedReason::AdcBits(40),
            MalformedReason::ChannelCount(0),
        ]
    );
    assert_eq!(
        &reasons[9..],
        &[
            MalformedReason::ZeroPeriod,
            MalformedReason::LsbVolts,
            MalformedReason::LsbVolts,
            MalformedReason::LsbVolts,
            MalformedReason::ZeroVolts,
        ]
    );
}

#[test]
fn codes_outside_the_adc_range_mark_the_channel_invalid() {
    let mut s = sample(1, 0, 4, 0);
    s.codes[1] = 65_536;
    s.codes[3] = -1;
    let frames = [Frame::BoardInfo(info(0, 4)), Frame::Sample(s)];
    let (events, c) = decode(&bytes_of(&frames));
    let Frame::Sample(got) = frames_of(&events)[1] else {
        panic!("a sample")
    };
    assert_eq!(got.invalid, 0b1010);
    assert_eq!(c.code_range_errors, 2);
    // Without a BOARD_INFO the range is unknown, unless the configuration gives it.
    let (events, _) = decode(&bytes_of(&[Frame::Sample(s)]));
    let Frame::Sample(got) = frames_of(&events)[0] else {
        panic!("a sample")
    };
    assert_eq!(got.invalid, 0);
    let mut decoder = Decoder::with_board_params(4, 16);
    let mut invalid = None;
    decoder.feed(&bytes_of(&[Frame::Sample(s)]), |e| {
        if let Event::Frame {
            frame: Frame::Sample(s),
            ..
        } = e
        {
            invalid = Some(s.invalid);
        }
    });
    assert_eq!(invalid, Some(0b1010));
}

#[test]
fn a_frame_cut_by_the_end_of_the_stream_is_truncated() {
    let bytes = bytes_of(&board_stream(0, 3, 4));
    let cut = &bytes[..bytes.len() - 5];
    let mut decoder = Decoder::new();
    let mut events = Vec::new();
    decoder.feed(cut, |e| events.push(e));
    assert_eq!(decoder.buffered(), 46 - 5);
    decoder.finish(|e| events.push(e));
    assert_eq!(decoder.buffered(), 0);
    let c = decoder.counters();
    assert_eq!(c.truncated_frames, 1);
    assert_eq!(c.bytes_discarded, 46 - 5);
    assert_eq!(frames_of(&events).len(), 2);
}

#[test]
fn the_buffer_stays_bounded_on_endless_false_syncs() {
    let mut decoder = Decoder::new();
    let junk: Vec<u8> = [0xA5, 0x5A].repeat(1 << 16);
    let mut rejected = 0;
    for chunk in junk.chunks(1000) {
        decoder.feed(chunk, |_| rejected += 1);
        assert!(decoder.buffered() < frame::MAX_FRAME_LEN);
    }
    decoder.finish(|_| {});
    let c = decoder.counters();
    assert_eq!(c.bytes_discarded, junk.len() as u64);
    assert_eq!(c.frames, 0);
    assert!(rejected > 0);
}

/// A stream of frames from a board with `n` channels: BOARD_INFO first and every `every`.
fn arb_frames() -> impl Strategy<Value = Vec<Frame>> {
    (1_u8..=16, 1_usize..60, any::<u32>(), 2_u32..40).prop_flat_map(|(n, count, seq0, every)| {
        proptest::collection::vec(
            (proptest::array::uniform16(0_i32..65_536), any::<u16>()),
            count,
        )
        .prop_map(move |rows| {
            rows.into_iter()
                .enumerate()
                .map(|(i, (codes, saturated))| {
                    let seq = seq0.wrapping_add(i as u32);
                    if i as u32 % every == 0 {
                        Frame::BoardInfo(info(seq, n))
                    } else {
                        let mut s = sample(seq, 5_000 * i as u64, n, 0);
                        s.codes[..usize::from(n)].copy_from_slice(&codes[..usize::from(n)]);
                        s.saturated = saturated;
                        Frame::Sample(s)
                    }
                })
                .collect()
        })
    })
}

/// Cut points for chunking a stream of `len` bytes.
fn chunks_at<'a>(bytes: &'a [u8], cuts: &[usize]) -> Vec<&'a [u8]> {
    let mut cuts: Vec<usize> = cuts.iter().map(|c| c % (bytes.len() + 1)).collect();
    cuts.sort_unstable();
    let mut parts = Vec::new();
    let mut at = 0;
    for c in cuts {
        parts.push(&bytes[at..c]);
        at = c;
    }
    parts.push(&bytes[at..]);
    parts
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Garbage between frames: every frame comes back, in order, nothing counted lost.
    #[test]
    fn frames_survive_garbage_between_them(
        frames in arb_frames(),
        garbage in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..80), 60),
        sync_bias in any::<bool>(),
    ) {
        let mut bytes = Vec::new();
        let mut garbage_len = 0;
        for (f, g) in frames.iter().zip(garbage.iter()) {
            let mut g = g.clone();
            if sync_bias {
                // Make false sync pairs frequent, the hard case for resynchronisation.
                for pair in g.chunks_mut(7) {
                    if pair.len() >= 2 { pair[0] = 0xA5; pair[1] = 0x5A; }
                }
            }
            garbage_len += g.len();
            bytes.extend(&g);
            bytes.extend(encode_to_vec(f).unwrap());
        }
        let (events, c) = decode(&bytes);
        prop_assert_eq!(frames_of(&events), frames.clone());
        prop_assert_eq!(c.lost_frames, 0);
        prop_assert_eq!(c.bytes_discarded, garbage_len as u64);
        prop_assert_eq!(c.frames, frames.len() as u64);
    }

    /// Garbage written over parts of the stream: exactly the frames it did not touch come
    /// back, and the touched ones between the first and last survivor are counted lost.
    #[test]
    fn frames_the_garbage_does_not_overlap_come_back(
        frames in arb_frames(),
        hits in proptest::collection::vec((any::<usize>(), 1_usize..40, any::<u8>()), 0..8),
    ) {
        let mut bytes = Vec::new();
        let mut spans = Vec::new();
        for f in &frames {
            let start = bytes.len();
            bytes.extend(encode_to_vec(f).unwrap());
            spans.push(start..bytes.len());
        }
        let mut touched = vec![false; frames.len()];
        for (at, len, fill) in hits {
            let at = at % bytes.len();
            let end = (at + len).min(bytes.len());
            let mut changed = false;
            for b in &mut bytes[at..end] {
                // Any change will do; xor with a non-zero value guarantees one.
                *b ^= fill | 1;
                changed = true;
            }
            if changed {
                for (i, span) in spans.iter().enumerate() {
                    if span.start < end && at < span.end {
                        touched[i] = true;
                    }
                }
            }
        }
        let expected: Vec<Frame> = frames.iter().zip(&touched)
            .filter(|(_, t)| !**t).map(|(f, _)| *f).collect();
        let (events, c) = decode(&bytes);
        prop_assert_eq!(frames_of(&events), expected);
        let kept: Vec<usize> = (0..frames.len()).filter(|&i| !touched[i]).collect();
        let lost_inside = match (kept.first(), kept.last()) {
            (Some(&a), Some(&b)) => (a..=b).filter(|&i| touched[i]).count(),
            _ => 0,
        };
        prop_assert_eq!(c.lost_frames, lost_inside as u64);
    }

    /// The output does not depend on how the stream is chunked.
    #[test]
    fn chunking_does_not_change_the_output(
        frames in arb_frames(),
        noise in proptest::collection::vec(any::<u8>(), 0..300),
        cuts in proptest::collection::vec(any::<usize>(), 0..40),
    ) {
        let mut bytes = noise.clone();
        bytes.extend(bytes_of(&frames));
        bytes.extend(&noise);
        let whole = decode(&bytes);
        let parts = chunks_at(&bytes, &cuts);
        let chunked = decode_chunks(&parts);
        prop_assert_eq!(&whole.0, &chunked.0);
        prop_assert_eq!(whole.1, chunked.1);
        let bytewise: Vec<&[u8]> = bytes.chunks(1).collect();
        prop_assert_eq!(whole, decode_chunks(&bytewise));
    }

    /// Frames removed from a stream show up exactly as lost frames.
    #[test]
    fn removed_frames_are_lost_frames(
        frames in arb_frames(),
        removed in proptest::collection::vec(any::<bool>(), 60),
    ) {
        let n = frames.len();
        // Keep the first and last, so every removal lies between two frames seen.
        let keep: Vec<bool> = (0..n).map(|i| i == 0 || i == n - 1 || !removed[i]).collect();
        let kept: Vec<Frame> = frames.iter().zip(&keep).filter(|(_, k)| **k).map(|(f, _)| *f).collect();
        let (events, c) = decode(&bytes_of(&kept));
        let lost_events: u64 = events.iter().map(|e| match e {
            Event::Lost { count, .. } => *count,
            _ => 0,
        }).sum();
        prop_assert_eq!(c.lost_frames, (n - kept.len()) as u64);
        prop_assert_eq!(lost_events, c.lost_frames);
        prop_assert_eq!(c.board_resets, 0);
        prop_assert_eq!(frames_of(&events), kept);
    }

    /// Random bytes: no panic, every byte accounted for, counters consistent.
    #[test]
    fn random_bytes_are_accounted_for(
        bytes in proptest::collection::vec(any::<u8>(), 0..4000),
        cuts in proptest::collection::vec(any::<usize>(), 0..10),
    ) {
        let mut decoder = Decoder::new();
        let mut framed = 0_u64;
        for part in chunks_at(&bytes, &cuts) {
            decoder.feed(part, |e| {
                if let Event::Frame { frame, .. } = e {
                    framed += frame_len_of(&frame);
                }
            });
            prop_assert!(decoder.buffered() < frame::MAX_FRAME_LEN);
        }
        decoder.finish(|_| {});
        let c = *decoder.counters();
        prop_assert_eq!(c.bytes, bytes.len() as u64);
        prop_assert!(c.bytes_discarded + framed <= c.bytes);
        prop_assert_eq!(c.frames, c.sample_frames + c.board_info_frames + c.malformed_frames + c.duplicate_frames);
    }
}

fn frame_len_of(frame: &Frame) -> u64 {
    encode_to_vec(frame).unwrap().len() as u64
}
