//! PNG figures without external crates.
//!
//! * [`png`]: PNG encoder (DEFLATE with fixed Huffman codes + LZ77, CRC-32, Adler-32);
//! * [`canvas`]: RGB raster with lines, rectangles, triangles, markers and bitmap text;
//! * [`colormap`]: viridis, blue–white–red and categorical colours; value scales;
//! * [`chart`]: 2D charts (lines, markers, histograms; linear or log axes; legend);
//! * [`map`]: scalar or label fields on a triangle mesh in material coordinates, with a colour bar;
//! * [`render3d`]: z-buffered, shaded orthographic rendering of a triangle mesh.
//!
//! A figure is a [`canvas::Canvas`]; [`canvas::Canvas::to_png`] gives the file bytes.

pub mod canvas;
pub mod chart;
pub mod colormap;
pub mod font;
pub mod map;
pub mod png;
pub mod render3d;
