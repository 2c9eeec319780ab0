//! A tiny proportional bitmap font of our own for the labels of the plots, so that no font file or
//! font crate is needed.
//!
//! Every glyph sits in a cell [`CELL_ROWS`] rows tall: rows 0–6 hold capitals and digits (the cap
//! height is [`CAP_ROWS`] = 7), lower-case letters use rows 2–6, and rows 7–8 hold descenders
//! (g, j, p, q, y, comma, underscore). Glyphs are 1–7 columns wide and followed by one empty column.
//! Superscript digits and minus (`⁰¹²³⁴⁵⁶⁷⁸⁹⁻`) are 3 × 5 and sit at the top of the cell, for
//! powers of ten. A character without a glyph is drawn as a hollow box.
//!
//! At `scale` s every font pixel becomes an s × s block. Text is drawn left to right from its
//! top-left corner `(x, y)`, or, with [`draw_text_vertical`], rotated a quarter turn
//! counter-clockwise so that it reads bottom to top (for a y-axis label).

use super::canvas::{Canvas, Rgb};

/// Rows of a glyph cell, descenders included.
pub const CELL_ROWS: i64 = 9;
/// Rows of a capital letter or digit, from the top of the cell to the baseline.
pub const CAP_ROWS: i64 = 7;

/// Glyph bitmaps: rows from the top separated by spaces, `#` ink and `.` paper; missing trailing
/// rows are empty. All rows of a glyph have the same length, which is the glyph's width.
const GLYPHS: &[(char, &str)] = &[
    (' ', "... ... ... ... ... ... ..."),
    ('0', ".###. #...# #..## #.#.# ##..# #...# .###."),
    ('1', "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###."),
    ('2', ".###. #...# ....# ...#. ..#.. .#... #####"),
    ('3', "##### ...#. ..#.. ...#. ....# #...# .###."),
    ('4', "...#. ..##. .#.#. #..#. ##### ...#. ...#."),
    ('5', "##### #.... ####. ....# ....# #...# .###."),
    ('6', "..##. .#... #.... ####. #...# #...# .###."),
    ('7', "##### ....# ...#. ..#.. .#... .#... .#..."),
    ('8', ".###. #...# #...# .###. #...# #...# .###."),
    ('9', ".###. #...# #...# .#### ....# ...#. .##.."),
    ('A', ".###. #...# #...# ##### #...# #...# #...#"),
    ('B', "####. #...# #...# ####. #...# #...# ####."),
    ('C', ".###. #...# #.... #.... #.... #...# .###."),
    ('D', "###.. #..#. #...# #...# #...# #..#. ###.."),
    ('E', "##### #.... #.... ####. #.... #.... #####"),
    ('F', "##### #.... #.... ####. #.... #.... #...."),
    ('G', ".###. #...# #.... #.### #...# #...# .####"),
    ('H', "#...# #...# #...# ##### #...# #...# #...#"),
    ('I', "### .#. .#. .#. .#. .#. ###"),
    ('J', "..### ...#. ...#. ...#. ...#. #..#. .##.."),
    ('K', "#...# #..#. #.#.. ##... #.#.. #..#. #...#"),
    ('L', "#.... #.... #.... #.... #.... #.... #####"),
    ('M', "#...# ##.## #.#.# #.#.# #...# #...# #...#"),
    ('N', "#...# #...# ##..# #.#.# #..## #...# #...#"),
    ('O', ".###. #...# #...# #...# #...# #...# .###."),
    ('P', "####. #...# #...# ####. #.... #.... #...."),
    ('Q', ".###. #...# #...# #...# #.#.# #..#. .##.#"),
    ('R', "####. #...# #...# ####. #.#.. #..#. #...#"),
    ('S', ".#### #.... #.... .###. ....# ....# ####."),
    ('T', "##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#.."),
    ('U', "#...# #...# #...# #...# #...# #...# .###."),
    ('V', "#...# #...# #...# #...# #...# .#.#. ..#.."),
    ('W', "#...# #...# #...# #.#.# #.#.# #.#.# .#.#."),
    ('X', "#...# #...# .#.#. ..#.. .#.#. #...# #...#"),
    ('Y', "#...# #...# .#.#. ..#.. ..#.. ..#.. ..#.."),
    ('Z', "##### ....# ...#. ..#.. .#... #.... #####"),
    ('a', "..... ..... .###. ....# .#### #...# .####"),
    ('b', "#.... #.... #.##. ##..# #...# #...# ####."),
    ('c', "..... ..... .###. #.... #.... #...# .###."),
    ('d', "....# ....# .##.# #..## #...# #...# .####"),
    ('e', "..... ..... .###. #...# ##### #.... .###."),
    ('f', "..## .#.. #### .#.. .#.. .#.. .#.."),
    ('g', "..... ..... .#### #...# #...# #...# .#### ....# .###."),
    ('h', "#.... #.... #.##. ##..# #...# #...# #...#"),
    ('i', ".#. ... ##. .#. .#. .#. ###"),
    ('j', "...# .... ..## ...# ...# ...# ...# #..# .##."),
    ('k', "#... #... #..# #.#. ##.. #.#. #..#"),
    ('l', "##. .#. .#. .#. .#. .#. ###"),
    ('m', "..... ..... ##.#. #.#.# #.#.# #.#.# #.#.#"),
    ('n', "..... ..... #.##. ##..# #...# #...# #...#"),
    ('o', "..... ..... .###. #...# #...# #...# .###."),
    ('p', "..... ..... ####. #...# #...# #...# ####. #.... #...."),
    ('q', "..... ..... .#### #...# #...# #...# .#### ....# ....#"),
    ('r', "..... ..... #.##. ##..# #.... #.... #...."),
    ('s', "..... ..... .#### #.... .###. ....# ####."),
    ('t', ".#.. .#.. #### .#.. .#.. .#.. ..##"),
    ('u', "..... ..... #...# #...# #...# #..## .##.#"),
    ('v', "..... ..... #...# #...# #...# .#.#. ..#.."),
    ('w', "..... ..... #...# #...# #.#.# #.#.# .#.#."),
    ('x', "..... ..... #...# .#.#. ..#.. .#.#. #...#"),
    ('y', "..... ..... #...# #...# #...# #...# .#### ....# .###."),
    ('z', "..... ..... ##### ...#. ..#.. .#... #####"),
    ('.', ".. .. .. .. .. ## ##"),
    (',', ".. .. .. .. .. ## ## .# #."),
    ('-', ".... .... .... #### .... .... ...."),
    ('+', "..... ..#.. ..#.. ##### ..#.. ..#.. ....."),
    ('=', "..... ..... ##### ..... ##### ..... ....."),
    ('(', "..# .#. #.. #.. #.. .#. ..# ..."),
    (')', "#.. .#. ..# ..# ..# .#. #.. ..."),
    ('[', "### #.. #.. #.. #.. #.. ###"),
    (']', "### ..# ..# ..# ..# ..# ###"),
    ('/', "....# ....# ...#. ..#.. .#... #.... #...."),
    (':', ".. .. ## ## .. ## ##"),
    (';', ".. .. ## ## .. ## ## .# #."),
    ('%', "##... ##..# ...#. ..#.. .#... #..## ...##"),
    ('_', "..... ..... ..... ..... ..... ..... ..... #####"),
    ('!', "# # # # # . #"),
    ('?', ".###. #...# ....# ...#. ..#.. ..... ..#.."),
    ('\'', "# # . . . . ."),
    ('"', "#.# #.# ... ... ... ... ..."),
    ('*', "..... ..#.. #.#.# .###. #.#.# ..#.. ....."),
    ('<', "...# ..#. .#.. #... .#.. ..#. ...#"),
    ('>', "#... .#.. ..#. ...# ..#. .#.. #..."),
    ('&', ".##.. #..#. #.#.. .#... #.#.# #..#. .##.#"),
    ('#', ".#.#. .#.#. ##### .#.#. ##### .#.#. .#.#."),
    ('°', ".##. #..# #..# .##. .... .... ...."),
    ('·', ".. .. .. ## ## .. .."),
    ('×', "..... #...# .#.#. ..#.. .#.#. #...# ....."),
    ('≤', "...## .##.. #.... .##.. ...## ..... #####"),
    (
        '∞',
        "....... ....... .##.##. #..#..# #..#..# .##.##. .......",
    ),
    ('α', "..... ..... .##.# #..#. #..#. #..#. .##.#"),
    ('ε', "..... ..... .###. #.... .##.. #.... .###."),
    ('⁰', "### #.# #.# #.# ###"),
    ('¹', ".#. ##. .#. .#. ###"),
    ('²', "### ..# ### #.. ###"),
    ('³', "### ..# .## ..# ###"),
    ('⁴', "#.# #.# ### ..# ..#"),
    ('⁵', "### #.. ### ..# ###"),
    ('⁶', "### #.. ### #.# ###"),
    ('⁷', "### ..# .#. .#. .#."),
    ('⁸', "### #.# ### #.# ###"),
    ('⁹', "### #.# ### ..# ###"),
    ('⁻', "... ... ### ... ..."),
];

/// The hollow box drawn for a character without a glyph.
const MISSING: &str = "#### #..# #..# #..# #..# #..# ####";

/// The bitmap of `c`: its rows from the top (ink = `#`).
fn glyph(c: char) -> &'static str {
    GLYPHS
        .iter()
        .find(|(g, _)| *g == c)
        .map_or(MISSING, |(_, rows)| rows)
}

/// Width of a glyph in font pixels (without the spacing column).
fn glyph_width(c: char) -> i64 {
    glyph(c).split(' ').next().map_or(0, |row| row.len() as i64)
}

/// Whether `c` has a glyph of its own (otherwise it is drawn as a box).
pub fn has_glyph(c: char) -> bool {
    GLYPHS.iter().any(|(g, _)| *g == c)
}

/// The width in pixels of `text` drawn at `scale`: from the left edge of the first glyph to the right
/// edge of the last one, without the trailing spacing column; 0 for empty text.
pub fn text_width(text: &str, scale: u32) -> i64 {
    let columns: i64 = text.chars().map(|c| glyph_width(c) + 1).sum();
    (columns - 1).max(0) * scale as i64
}

/// The height in pixels of a line of text at `scale`, descenders included.
pub fn text_height(scale: u32) -> i64 {
    CELL_ROWS * scale as i64
}

/// Calls `ink(column, row)` for every inked font pixel of `text`, columns counted along the text.
fn for_each_ink(text: &str, mut ink: impl FnMut(i64, i64)) {
    let mut pen = 0;
    for c in text.chars() {
        let rows = glyph(c);
        for (row, bits) in rows.split(' ').enumerate() {
            for (column, bit) in bits.bytes().enumerate() {
                if bit == b'#' {
                    ink(pen + column as i64, row as i64);
                }
            }
        }
        pen += glyph_width(c) + 1;
    }
}

/// Draws `text` with its cell's top-left corner at `(x, y)`: left to right, `scale` pixels per font
/// pixel, clipped to the canvas. The baseline is at `y + CAP_ROWS·scale`.
pub fn draw_text(canvas: &mut Canvas, x: i64, y: i64, text: &str, colour: Rgb, scale: u32) {
    let s = scale.max(1) as i64;
    for_each_ink(text, |column, row| {
        let (px, py) = (x + column * s, y + row * s);
        canvas.fill_rect(px, py, px + s, py + s, colour);
    });
}

/// Draws `text` turned a quarter turn counter-clockwise, reading bottom to top, inside the box whose
/// top-left corner is `(x, y)`: the box is `text_height(scale)` wide and `text_width(text, scale)`
/// tall, the tops of the letters face left.
pub fn draw_text_vertical(
    canvas: &mut Canvas,
    x: i64,
    y: i64,
    text: &str,
    colour: Rgb,
    scale: u32,
) {
    let s = scale.max(1) as i64;
    let length = text_width(text, scale.max(1));
    for_each_ink(text, |column, row| {
        let (px, py) = (x + row * s, y + length - (column + 1) * s);
        canvas.fill_rect(px, py, px + s, py + s, colour);
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_glyph_is_a_rectangle_of_ink_and_paper() {
        for &(c, rows) in GLYPHS.iter().chain([(' ', MISSING)].iter()) {
            let rows: Vec<&str> = rows.split(' ').collect();
            assert!(rows.len() as i64 <= CELL_ROWS, "{c:?} is too tall");
            assert!(
                rows.iter()
                    .all(|r| r.len() == rows[0].len() && !r.is_empty()),
                "{c:?} has ragged rows"
            );
            assert!(
                rows.iter()
                    .all(|r| r.bytes().all(|b| b == b'#' || b == b'.'))
            );
        }
        let mut seen = std::collections::HashSet::new();
        assert!(
            GLYPHS.iter().all(|(c, _)| seen.insert(*c)),
            "duplicate glyph"
        );
    }

    #[test]
    fn the_required_characters_have_glyphs() {
        let required =
            "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz .,-+=()/:%_°∞αε";
        for c in required.chars() {
            assert!(has_glyph(c), "no glyph for {c:?}");
        }
        assert!(!has_glyph('€'));
    }

    #[test]
    fn vertical_text_is_the_horizontal_text_turned() {
        let text = "E_v 10%";
        let (w, h) = (text_width(text, 2), text_height(2));
        let mut flat = Canvas::new(w as usize, h as usize, [255; 3]);
        draw_text(&mut flat, 0, 0, text, [0; 3], 2);
        let mut turned = Canvas::new(h as usize, w as usize, [255; 3]);
        draw_text_vertical(&mut turned, 0, 0, text, [0; 3], 2);
        for y in 0..h {
            for x in 0..w {
                assert_eq!(flat.get(x, y), turned.get(y, w - 1 - x));
            }
        }
    }
}
