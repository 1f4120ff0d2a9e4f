//! Episode clips as animated GIFs: one clip, or several side by side in a grid.
//!
//! A clip is the frames of one episode (already captioned by [`crate::sim::Renderer`]). Clips
//! play one after another or side by side in a grid, where a clip that ends before the longest
//! one holds its last frame. Every clip's last frame, and the frames it holds, get a coloured
//! border: green for a success, red for a failure. The GIF plays at the control rate (20 Hz, 5
//! centiseconds per frame) times the frame stride, and holds each end for a second.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::sim::Image;

/// One episode's frames and how it ended.
#[derive(Debug, Clone)]
pub struct Clip {
    pub frames: Vec<Image>,
    pub success: bool,
}

const SUCCESS: [u8; 3] = [40, 200, 70];
const FAILURE: [u8; 3] = [210, 40, 40];
const GAP: [u8; 3] = [16, 16, 16];
/// Pixels between cells of a grid, and the width of the end-of-episode border.
const GAP_PX: usize = 4;
const BORDER_PX: usize = 4;

/// How several clips share one GIF.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// One after another.
    Sequence,
    /// Side by side, `columns` cells per row (the rows follow; 0: one row).
    Grid { columns: usize },
}

/// How long the last frame of an episode (a sequence) or of the grid stays up, in centiseconds.
pub const HOLD_CS: u16 = 100;

/// Centiseconds per frame at the 20 Hz control rate for frames taken every `stride` env steps.
pub fn control_rate_delay(stride: usize) -> u16 {
    (5 * stride.max(1)).min(u16::MAX as usize) as u16
}

/// The GIF's frames, each with how long it shows: `delay_cs` for each, [`HOLD_CS`] for the end
/// of each episode (sequence) or of all of them (grid).
pub fn compose(clips: &[Clip], layout: Layout, delay_cs: u16) -> Result<Vec<(Image, u16)>, String> {
    let with_hold = |frames: Vec<Image>| {
        let n = frames.len();
        frames
            .into_iter()
            .enumerate()
            .map(move |(i, f)| (f, if i + 1 == n { HOLD_CS } else { delay_cs }))
    };
    match layout {
        Layout::Grid { columns } => Ok(with_hold(grid_frames(clips, columns)?).collect()),
        Layout::Sequence => {
            frame_size(clips)?;
            let mut out = Vec::new();
            for clip in clips {
                out.extend(with_hold(grid_frames(std::slice::from_ref(clip), 1)?));
            }
            Ok(out)
        }
    }
}

/// The one size of every frame of `clips`: an error if they have none or two sizes.
fn frame_size(clips: &[Clip]) -> Result<(usize, usize), String> {
    let mut frames = clips.iter().flat_map(|c| &c.frames);
    let first = frames.next().ok_or_else(|| "no frames to write".to_string())?;
    let (w, h) = (first.width, first.height);
    match frames.find(|f| (f.width, f.height) != (w, h)) {
        Some(bad) => Err(format!("frames of {w}x{h} and {}x{} in one GIF", bad.width, bad.height)),
        None => Ok((w, h)),
    }
}

/// The frames of `clips` laid out side by side: frame `t` of the result shows each clip at
/// `min(t, len − 1)`. All frames of all clips must have one size.
pub fn grid_frames(clips: &[Clip], columns: usize) -> Result<Vec<Image>, String> {
    let (w, h) = frame_size(clips)?;
    let n = clips.len();
    let cols = if columns == 0 { n } else { columns.min(n) };
    let rows = n.div_ceil(cols);
    let (gw, gh) = (cols * w + (cols - 1) * GAP_PX, rows * h + (rows - 1) * GAP_PX);
    let len = clips.iter().map(|c| c.frames.len()).max().unwrap_or(0);
    let mut out = Vec::with_capacity(len);
    let mut ended: Vec<Option<Image>> = vec![None; n];
    for t in 0..len {
        let mut canvas = Image::filled(gw, gh, GAP);
        for (i, clip) in clips.iter().enumerate() {
            let Some(last) = clip.frames.len().checked_sub(1) else { continue };
            let cell = if t < last {
                &clip.frames[t]
            } else {
                ended[i].get_or_insert_with(|| {
                    let mut f = clip.frames[last].clone();
                    f.frame(BORDER_PX, if clip.success { SUCCESS } else { FAILURE });
                    f
                })
            };
            canvas.blit(cell, (i % cols) * (w + GAP_PX), (i / cols) * (h + GAP_PX));
        }
        out.push(canvas);
    }
    Ok(out)
}

/// Writes `frames` (all of one size), each shown for its centiseconds, as a looping GIF.
///
/// After the first, each frame is stored as the rectangle that bounds its changes from the one
/// before, drawn over it, with the unchanged pixels inside transparent: a rendered scene is
/// mostly static, so this is several times smaller than full frames. Each rectangle gets its
/// own palette.
pub fn write_gif(out: &mut impl Write, frames: &[(Image, u16)]) -> Result<(), gif::EncodingError> {
    let Some((first, _)) = frames.first() else { return Ok(()) };
    let (w, h) = (first.width as u16, first.height as u16);
    let mut enc = gif::Encoder::new(out, w, h, &[])?;
    enc.set_repeat(gif::Repeat::Infinite)?;
    let mut prev: Option<&Image> = None;
    for (f, delay) in frames {
        let (x0, y0, x1, y1) = match prev {
            Some(p) => changed_box(p, f).unwrap_or((0, 0, 1, 1)),
            None => (0, 0, f.width, f.height),
        };
        // Inside the box, a pixel that did not change is transparent: the one drawn before
        // shows through, and runs of them compress well.
        let mut rgba = Vec::with_capacity(4 * (x1 - x0) * (y1 - y0));
        for y in y0..y1 {
            for x in x0..x1 {
                let i = 3 * (y * f.width + x);
                let px = &f.rgb[i..i + 3];
                let same = prev.is_some_and(|p| &p.rgb[i..i + 3] == px);
                rgba.extend_from_slice(px);
                rgba.push(if same { 0 } else { 255 });
            }
        }
        // NeuQuant at speed 10: a palette per rectangle.
        let (bw, bh) = ((x1 - x0) as u16, (y1 - y0) as u16);
        let mut frame = gif::Frame::from_rgba_speed(bw, bh, &mut rgba, 10);
        (frame.left, frame.top, frame.delay) = (x0 as u16, y0 as u16, *delay);
        frame.dispose = gif::DisposalMethod::Keep;
        enc.write_frame(&frame)?;
        prev = Some(f);
    }
    Ok(())
}

/// The half-open pixel box `(x0, y0, x1, y1)` where `b` differs from `a`, if anywhere.
fn changed_box(a: &Image, b: &Image) -> Option<(usize, usize, usize, usize)> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..b.height {
        let row = 3 * y * b.width..3 * (y + 1) * b.width;
        let (ra, rb) = (&a.rgb[row.clone()], &b.rgb[row]);
        if ra == rb {
            continue;
        }
        let first = ra.chunks_exact(3).zip(rb.chunks_exact(3)).position(|(p, q)| p != q);
        let last = ra.chunks_exact(3).zip(rb.chunks_exact(3)).rposition(|(p, q)| p != q);
        if let (Some(f), Some(l)) = (first, last) {
            (x0, x1, y0, y1) = (x0.min(f), x1.max(l + 1), y0.min(y), y + 1);
        }
    }
    (x1 > 0).then_some((x0, y0, x1, y1))
}

/// Writes `clips` as laid out by `layout` to the GIF file `path`; returns the number of frames
/// written. Errors name the file.
pub fn write_clips(
    path: &Path,
    clips: &[Clip],
    layout: Layout,
    delay_cs: u16,
) -> Result<usize, String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let frames = compose(clips, layout, delay_cs).map_err(|e| err(&e))?;
    let (w, h) = (frames[0].0.width, frames[0].0.height);
    if w > u16::MAX as usize || h > u16::MAX as usize {
        return Err(err(&format!("a {w}x{h} GIF is too large (65535 at most per side)")));
    }
    let file = File::create(path).map_err(|e| err(&e))?;
    let mut out = BufWriter::new(file);
    write_gif(&mut out, &frames).map_err(|e| err(&e))?;
    out.flush().map_err(|e| err(&e))?;
    Ok(frames.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(len: usize, shade: u8, success: bool) -> Clip {
        Clip { frames: (0..len).map(|_| Image::filled(12, 10, [shade; 3])).collect(), success }
    }

    #[test]
    fn grid_holds_ended_clips_with_a_border_of_their_outcome() {
        let frames = grid_frames(&[clip(3, 100, true), clip(5, 50, false)], 0).unwrap();
        assert_eq!(frames.len(), 5);
        assert_eq!((frames[0].width, frames[0].height), (12 + GAP_PX + 12, 10));
        // Clip 0 runs at t = 0, 1; from its last frame on it carries a green border.
        assert_eq!(frames[1].pixel(0, 0), [100; 3]);
        assert_eq!(frames[2].pixel(0, 0), SUCCESS);
        assert_eq!(frames[4].pixel(0, 0), SUCCESS);
        assert_eq!(frames[4].pixel(6, 5), [100; 3], "inside the border, the clip's last frame");
        // Clip 1 has no border until its own end, then a red one.
        assert_eq!(frames[3].pixel(12 + GAP_PX, 0), [50; 3]);
        assert_eq!(frames[4].pixel(12 + GAP_PX, 0), FAILURE);
        assert_eq!(frames[0].pixel(12, 0), GAP);
    }

    #[test]
    fn grid_wraps_rows_and_rejects_mixed_sizes() {
        let clips = [clip(1, 1, true), clip(1, 2, true), clip(1, 3, true)];
        let f = grid_frames(&clips, 2).unwrap();
        assert_eq!((f[0].width, f[0].height), (24 + GAP_PX, 20 + GAP_PX));
        let mut odd = clip(2, 1, true);
        odd.frames[1] = Image::filled(9, 10, [0; 3]);
        assert!(grid_frames(&[odd], 0).unwrap_err().contains("12x10 and 9x10"));
        assert!(grid_frames(&[], 0).is_err());
    }

    #[test]
    fn a_sequence_plays_each_clip_and_holds_its_end() {
        let clips = [clip(3, 100, true), clip(2, 50, false)];
        let f = compose(&clips, Layout::Sequence, 5).unwrap();
        let delays: Vec<u16> = f.iter().map(|(_, d)| *d).collect();
        assert_eq!(delays, [5, 5, HOLD_CS, 5, HOLD_CS]);
        assert_eq!(f[1].0.pixel(0, 0), [100; 3]);
        assert_eq!(f[2].0.pixel(0, 0), SUCCESS);
        assert_eq!(f[3].0.pixel(0, 0), [50; 3]);
        assert_eq!(f[4].0.pixel(0, 0), FAILURE);
        let g = compose(&clips, Layout::Grid { columns: 0 }, 5).unwrap();
        assert_eq!(g.iter().map(|(_, d)| *d).collect::<Vec<_>>(), [5, 5, HOLD_CS]);
        assert_eq!(control_rate_delay(1), 5);
        assert_eq!(control_rate_delay(3), 15);
    }

    #[test]
    fn changed_boxes_bound_the_differences() {
        let a = Image::filled(10, 8, [0; 3]);
        let mut b = a.clone();
        assert_eq!(changed_box(&a, &b), None);
        b.blit(&Image::filled(2, 3, [9; 3]), 4, 2);
        b.blit(&Image::filled(1, 1, [9; 3]), 7, 6);
        assert_eq!(changed_box(&a, &b), Some((4, 2, 8, 7)));
    }

    #[test]
    fn gif_round_trips_frame_count_size_delays_and_pictures() {
        // A grey background with a red square moving across: later frames store only the
        // rectangle that changed; drawn over each other they give back every frame.
        let frames: Vec<(Image, u16)> = (0..7)
            .map(|i| {
                let mut f = Image::filled(16, 6, [90; 3]);
                f.blit(&Image::filled(3, 3, [200, 20, 20]), 2 * i, 2);
                (f, 10 + i as u16)
            })
            .collect();
        let mut buf = Vec::new();
        write_gif(&mut buf, &frames).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut d = opts.read_info(buf.as_slice()).unwrap();
        assert_eq!((d.width(), d.height()), (16, 6));
        let mut canvas = vec![0u8; 16 * 6 * 3];
        let (mut n, mut transparent) = (0, 0);
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!(f.delay, 10 + n as u16);
            if n > 0 {
                assert!(f.width < 16, "frame {n} stored whole");
            }
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    let s = 4 * (y * f.width as usize + x);
                    let t = 3 * ((y + f.top as usize) * 16 + x + f.left as usize);
                    // A transparent pixel keeps what is under it.
                    if f.buffer[s + 3] != 0 {
                        canvas[t..t + 3].copy_from_slice(&f.buffer[s..s + 3]);
                    } else {
                        transparent += 1;
                    }
                }
            }
            // Two colours survive quantisation exactly.
            assert!(canvas == frames[n].0.rgb, "frame {n} differs");
            n += 1;
        }
        assert_eq!(n, 7);
        assert!(transparent > 0, "no pixel was left to show through");
    }
}
