//! Images: 8-bit codes, PNG encoding, the hardware-against-exact error figures, the error heat
//! map with its legend, and ꟻLIP.

use crate::error::{Error, Result};
use crate::scene::math::Vec3;
use crate::scene::Frame;

/// The 8-bit code of an intensity: clamped to [0, 1], then ⌊255·I + ½⌋.
pub fn code_of_intensity(i: f64) -> u8 {
    (255.0 * i.clamp(0.0, 1.0) + 0.5).floor() as u8
}

/// An RGB image, 8 bits per channel, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgb {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width × height × 3` bytes.
    pub data: Vec<u8>,
}

impl Rgb {
    /// The frame's image: covered pixels in `colors` (raster order), the rest `background`.
    pub fn compose(frame: &Frame, background: Vec3, colors: &[[u8; 3]]) -> Rgb {
        let bg = background.map(code_of_intensity);
        let mut data = bg.repeat(frame.width * frame.height);
        for (s, c) in frame.samples.iter().zip(colors) {
            let at = 3 * (s.y as usize * frame.width + s.x as usize);
            data[at..at + 3].copy_from_slice(c);
        }
        Rgb {
            width: frame.width,
            height: frame.height,
            data,
        }
    }

    /// The PNG file's bytes (the same image gives the same bytes).
    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().expect("writing to memory");
            writer
                .write_image_data(&self.data)
                .expect("writing to memory");
        }
        out
    }
}

/// How far the hardware's covered pixels are from the exact ones, in 8-bit levels.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Errors {
    /// Peak signal-to-noise ratio over the covered pixels' channels, in dB; `None` (JSON null)
    /// when the images agree on every covered pixel.
    pub psnr_db: Option<f64>,
    /// Largest channel difference.
    pub max_channel_error: u8,
    /// Mean channel difference over the covered pixels' channels.
    pub mean_channel_error: f64,
    /// Covered pixels with any channel different.
    pub pixels_differing: usize,
}

/// The error figures of `hardware` against `exact`, pixel by pixel.
pub fn errors(hardware: &[[u8; 3]], exact: &[[u8; 3]]) -> Errors {
    let mut e = Errors::default();
    let (mut sum, mut squares) = (0u64, 0u64);
    for (h, x) in hardware.iter().zip(exact) {
        let mut differs = false;
        for c in 0..3 {
            let d = h[c].abs_diff(x[c]);
            e.max_channel_error = e.max_channel_error.max(d);
            sum += d as u64;
            squares += (d as u64) * (d as u64);
            differs |= d != 0;
        }
        e.pixels_differing += differs as usize;
    }
    let channels = 3.0 * hardware.len() as f64;
    if !hardware.is_empty() {
        e.mean_channel_error = sum as f64 / channels;
    }
    if squares > 0 {
        let mse = squares as f64 / channels;
        e.psnr_db = Some(10.0 * (255.0f64 * 255.0 / mse).log10());
    }
    e
}

/// Mean ꟻLIP (LDR) of `test` against `reference` over the whole image, and its error map
/// coloured with the magma map.
pub fn flip(reference: &Rgb, test: &Rgb) -> (f64, Rgb) {
    let w = reference.width as u32;
    let h = reference.height as u32;
    let map = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, &reference.data),
        nv_flip::FlipImageRgb8::with_data(w, h, &test.data),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mean = nv_flip::FlipPool::from_image(&map).mean() as f64;
    let colored = map.apply_color_lut(&nv_flip::magma_lut());
    (
        mean,
        Rgb {
            width: reference.width,
            height: reference.height,
            data: colored.to_vec(),
        },
    )
}

/// Colour of an error of `levels` in the heat map, and the legend's bands.
const BANDS: [(u8, u8, [u8; 3], &str); 7] = [
    (0, 0, [60, 60, 60], "0 (exact)"),
    (1, 1, [40, 90, 220], "1 level"),
    (2, 2, [30, 180, 80], "2 levels"),
    (3, 3, [230, 220, 40], "3 levels"),
    (4, 7, [240, 140, 20], "4-7 levels"),
    (8, 15, [220, 30, 30], "8-15 levels"),
    (16, 255, [255, 255, 255], ">= 16 levels"),
];

/// The heat-map colour of an error of `levels`.
pub fn heat(levels: u8) -> [u8; 3] {
    BANDS
        .iter()
        .find(|b| (b.0..=b.1).contains(&levels))
        .map(|b| b.2)
        .expect("the bands cover 0..=255")
}

/// Width of the legend beside the heat map, in pixels.
const LEGEND_WIDTH: u32 = 190;

/// The heat map of the largest channel difference at each covered pixel (background black),
/// with a legend of the colours and the image's figures to its right.
pub fn error_map(
    frame: &Frame,
    hardware: &[[u8; 3]],
    exact: &[[u8; 3]],
    e: &Errors,
) -> Result<Rgb> {
    use plotters::prelude::*;
    crate::accuracy::plot::register_font();
    let (w, h) = (frame.width as u32, frame.height as u32);
    let total = (w + LEGEND_WIDTH, h.max(260));
    let mut data = vec![0u8; (total.0 * total.1 * 3) as usize];
    let fail = |e: &dyn std::fmt::Debug| Error::new(format!("cannot draw the error map: {e:?}"));
    {
        let root = BitMapBackend::with_buffer(&mut data, total).into_drawing_area();
        root.fill(&BLACK).map_err(|e| fail(&e))?;
        for (s, (a, b)) in frame.samples.iter().zip(hardware.iter().zip(exact)) {
            let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0);
            let [r, g, bl] = heat(d);
            root.draw_pixel((s.x as i32, s.y as i32), &RGBColor(r, g, bl))
                .map_err(|e| fail(&e))?;
        }
        let font = (crate::accuracy::plot::FONT, 13).into_font().color(&WHITE);
        let x0 = w as i32 + 12;
        root.draw(&Text::new("max channel error", (x0, 8), font.clone()))
            .map_err(|e| fail(&e))?;
        for (i, band) in BANDS.iter().enumerate() {
            let y = 30 + 20 * i as i32;
            let [r, g, b] = band.2;
            root.draw(&Rectangle::new(
                [(x0, y), (x0 + 14, y + 14)],
                RGBColor(r, g, b).filled(),
            ))
            .map_err(|e| fail(&e))?;
            root.draw(&Text::new(band.3, (x0 + 22, y), font.clone()))
                .map_err(|e| fail(&e))?;
        }
        let y = 30 + 20 * BANDS.len() as i32 + 6;
        let lines = [
            format!("max {} levels", e.max_channel_error),
            format!("mean {:.4} levels", e.mean_channel_error),
            format!("{} pixels differ", e.pixels_differing),
            match e.psnr_db {
                Some(p) => format!("PSNR {p:.2} dB"),
                None => "PSNR inf (exact)".to_string(),
            },
        ];
        for (i, line) in lines.iter().enumerate() {
            root.draw(&Text::new(
                line.as_str(),
                (x0, y + 18 * i as i32),
                font.clone(),
            ))
            .map_err(|e| fail(&e))?;
        }
        root.present().map_err(|e| fail(&e))?;
    }
    Ok(Rgb {
        width: total.0 as usize,
        height: total.1 as usize,
        data,
    })
}
