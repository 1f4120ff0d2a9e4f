//! Episode clips as animated GIFs: one clip, or several side by side in a grid.
//!
//! A clip is the frames of one episode (already captioned by [`crate::sim::Renderer`]). Clips
//! play one after another or side by side in a grid, where a clip that ends before the longest
//! one holds its last frame. Every clip's last frame, and the frames it holds, get a coloured
//! border: green for a success, red for a failure. The GIF plays at the control rate (20 Hz, 5
//! centiseconds per frame) times the frame stride, and holds each end for a second.
//!
//! Frames stream: [`GridComposer`] lays out each time step as the clips' frames arrive and
//! [`GifWriter`] encodes it at once, so a video holds the frames on screen, not all of them
//! (a 500-frame 320×240 clip held whole is about 115 MB).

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
    let size = frame_size(clips)?;
    let mut grid = GridComposer::new(clips.len(), columns, size);
    let success: Vec<bool> = clips.iter().map(|c| c.success).collect();
    let len = clips.iter().map(|c| c.frames.len()).max().unwrap_or(0);
    let mut out = Vec::with_capacity(len);
    for t in 0..=len {
        let next = clips.iter().map(|c| c.frames.get(t).cloned()).collect();
        if let Some((canvas, _)) = grid.step(next, &success)? {
            out.push(canvas);
        }
    }
    Ok(out)
}

/// Clips side by side, composed one time step behind their frames: a clip's last frame gets
/// the border of its outcome, and only the next step tells that a frame was the last. Holds
/// one frame per clip.
pub struct GridComposer {
    cols: usize,
    cell: (usize, usize),
    canvas: (usize, usize),
    /// Each clip's frame at the current step (its bordered last frame once it has ended).
    shown: Vec<Option<Image>>,
    ended: Vec<bool>,
    started: bool,
}

impl GridComposer {
    /// `n` clips of `cell`-sized frames, `columns` per row (0: one row).
    pub fn new(n: usize, columns: usize, cell: (usize, usize)) -> GridComposer {
        let cols = if columns == 0 { n.max(1) } else { columns.min(n.max(1)) };
        let rows = n.div_ceil(cols).max(1);
        let canvas = (cols * cell.0 + (cols - 1) * GAP_PX, rows * cell.1 + (rows - 1) * GAP_PX);
        GridComposer {
            cols,
            cell,
            canvas,
            shown: vec![None; n],
            ended: vec![false; n],
            started: false,
        }
    }

    /// The canvas size in pixels.
    pub fn size(&self) -> (usize, usize) {
        self.canvas
    }

    /// Takes each clip's next frame (`None` once it has ended, `success[i]` saying how) and
    /// returns the previous step's canvas, with whether it is the last (every clip ended).
    pub fn step(
        &mut self,
        next: Vec<Option<Image>>,
        success: &[bool],
    ) -> Result<Option<(Image, bool)>, String> {
        if next.len() != self.shown.len() {
            return Err(format!("{} frames for a grid of {} clips", next.len(), self.shown.len()));
        }
        if let Some(f) = next.iter().flatten().find(|f| (f.width, f.height) != self.cell) {
            let (w, h) = self.cell;
            return Err(format!("frames of {w}x{h} and {}x{} in one GIF", f.width, f.height));
        }
        let last = next.iter().all(Option::is_none);
        let out = match self.started {
            false => None,
            true => {
                for (i, n) in next.iter().enumerate() {
                    if let (None, false, Some(f)) = (n, self.ended[i], self.shown[i].as_mut()) {
                        f.frame(BORDER_PX, if success[i] { SUCCESS } else { FAILURE });
                        self.ended[i] = true;
                    }
                }
                Some((self.compose(), last))
            }
        };
        for (i, n) in next.into_iter().enumerate() {
            if let Some(f) = n {
                self.shown[i] = Some(f);
            }
        }
        self.started = !last;
        Ok(out)
    }

    fn compose(&self) -> Image {
        let (w, h) = self.cell;
        let mut canvas = Image::filled(self.canvas.0, self.canvas.1, GAP);
        for (i, cell) in self.shown.iter().enumerate() {
            if let Some(cell) = cell {
                canvas.blit(cell, (i % self.cols) * (w + GAP_PX), (i / self.cols) * (h + GAP_PX));
            }
        }
        canvas
    }
}

/// A GIF written frame by frame: only the previous frame is kept, for the changed-rectangle
/// encoding of [`write_gif`].
pub struct GifWriter<W: Write> {
    enc: gif::Encoder<W>,
    prev: Option<Image>,
    size: (usize, usize),
    frames: usize,
}

impl GifWriter<BufWriter<File>> {
    /// A GIF file at `path` of `size` frames. Errors name the file.
    pub fn create(path: &Path, size: (usize, usize)) -> Result<Self, String> {
        let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        if size.0 > u16::MAX as usize || size.1 > u16::MAX as usize {
            let (w, h) = size;
            return Err(err(&format!("a {w}x{h} GIF is too large (65535 at most per side)")));
        }
        let file = File::create(path).map_err(|e| err(&e))?;
        GifWriter::new(BufWriter::new(file), size).map_err(|e| err(&e))
    }
}

impl<W: Write> GifWriter<W> {
    pub fn new(out: W, size: (usize, usize)) -> Result<Self, String> {
        let text = |e: gif::EncodingError| e.to_string();
        let mut enc = gif::Encoder::new(out, size.0 as u16, size.1 as u16, &[]).map_err(text)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(text)?;
        Ok(GifWriter { enc, prev: None, size, frames: 0 })
    }

    /// Encodes `f`, shown for `delay` centiseconds. After the first, a frame is stored as the
    /// rectangle that bounds its changes from the one before, drawn over it, with the unchanged
    /// pixels inside transparent: a rendered scene is mostly static, so this is several times
    /// smaller than full frames. Each rectangle gets its own palette.
    pub fn push(&mut self, f: Image, delay: u16) -> Result<(), String> {
        let (w, h) = self.size;
        if (f.width, f.height) != self.size {
            return Err(format!("a {}x{} frame in a {w}x{h} GIF", f.width, f.height));
        }
        let prev = self.prev.as_ref();
        let (x0, y0, x1, y1) = match prev {
            Some(p) => changed_box(p, &f).unwrap_or((0, 0, 1, 1)),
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
        (frame.left, frame.top, frame.delay) = (x0 as u16, y0 as u16, delay);
        frame.dispose = gif::DisposalMethod::Keep;
        self.enc.write_frame(&frame).map_err(|e| e.to_string())?;
        self.prev = Some(f);
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Ends the GIF and hands back the writer.
    pub fn finish(self) -> Result<W, String> {
        self.enc.into_inner().map_err(|e| e.to_string())
    }
}

/// Writes `frames` (all of one size), each shown for its centiseconds, as a looping GIF (see
/// [`GifWriter::push`]).
pub fn write_gif(out: &mut impl Write, frames: &[(Image, u16)]) -> Result<(), String> {
    let Some((first, _)) = frames.first() else { return Ok(()) };
    let mut w = GifWriter::new(out, (first.width, first.height))?;
    for (f, delay) in frames {
        w.push(f.clone(), *delay)?;
    }
    w.finish().map(|_| ())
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

    /// Frames pushed one by one as they come make the same file as the whole clips written at
    /// once, and a frame of another size is refused rather than encoded.
    #[test]
    fn a_streamed_gif_is_the_whole_one_byte_for_byte() {
        let clips = [clip(4, 100, true), clip(2, 50, false), clip(3, 150, true)];
        let mut whole = Vec::new();
        write_gif(&mut whole, &compose(&clips, Layout::Grid { columns: 2 }, 5).unwrap()).unwrap();
        let mut grid = GridComposer::new(3, 2, (12, 10));
        let mut gif = GifWriter::new(Vec::new(), grid.size()).unwrap();
        let success = [true, false, true];
        for t in 0..=4 {
            let next = clips.iter().map(|c| c.frames.get(t).cloned()).collect();
            if let Some((canvas, last)) = grid.step(next, &success).unwrap() {
                gif.push(canvas, if last { HOLD_CS } else { 5 }).unwrap();
            }
        }
        assert_eq!(gif.frames(), 4);
        assert_eq!(gif.finish().unwrap(), whole);
        let mut gif = GifWriter::new(Vec::new(), (12, 10)).unwrap();
        let e = gif.push(Image::filled(9, 10, [0; 3]), 5).unwrap_err();
        assert_eq!(e, "a 9x10 frame in a 12x10 GIF");
        let e = GridComposer::new(1, 1, (12, 10))
            .step(vec![Some(Image::filled(9, 10, [0; 3]))], &[true]);
        assert_eq!(e.unwrap_err(), "frames of 12x10 and 9x10 in one GIF");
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
