//! The explorer on terminals without UTF-8: every drawn cell mapped to ASCII after the
//! frame is drawn, so the views need no second spelling of their text.
//!
//! Braille chart dots become `*`, box drawing `+-|`, and the symbols of the labels and units
//! the nearest ASCII letter (`ω` w, `μ` u, `Δ` D, `²` 2, `−` -, `✗` x, `⚠` !). The mode is
//! chosen when the locale (LC_ALL, LC_CTYPE, LANG, the first set) does not name UTF-8, and by
//! `magswim tui --ascii`.

use ratatui::buffer::Buffer;

/// Whether the locale of these environment values (LC_ALL, LC_CTYPE, LANG, first set wins,
/// as the C library reads them) names a UTF-8 character set.
pub fn locale_is_utf8(lc_all: Option<&str>, lc_ctype: Option<&str>, lang: Option<&str>) -> bool {
    let locale = [lc_all, lc_ctype, lang]
        .into_iter()
        .flatten()
        .find(|v| !v.is_empty())
        .unwrap_or("");
    let l = locale.to_ascii_lowercase();
    l.contains("utf-8") || l.contains("utf8")
}

/// Whether this process's locale names UTF-8.
pub fn environment_is_utf8() -> bool {
    let var = |k: &str| std::env::var(k).ok();
    locale_is_utf8(
        var("LC_ALL").as_deref(),
        var("LC_CTYPE").as_deref(),
        var("LANG").as_deref(),
    )
}

/// Replaces every cell's symbol by its ASCII form ([`to_ascii`]).
pub fn asciify(buffer: &mut Buffer) {
    for cell in buffer.content.iter_mut() {
        let symbol = cell.symbol();
        if !symbol.is_ascii() {
            let c = symbol.chars().next().map_or(' ', to_ascii);
            cell.set_char(c);
        }
    }
}

/// The ASCII stand-in of a character the views draw.
pub fn to_ascii(c: char) -> char {
    match c {
        // Braille: a dot pattern, or none
        '\u{2800}' => ' ',
        '\u{2801}'..='\u{28FF}' => '*',
        // block elements and the cursor bar
        '▏' | '│' | '┃' | '║' | '╎' | '┆' => '|',
        '─' | '━' | '═' | '╌' | '┄' => '-',
        '┌' | '┐' | '└' | '┘' | '├' | '┤' | '┬' | '┴' | '┼' | '╭' | '╮' | '╯' | '╰' => {
            '+'
        }
        '█' | '▀' | '▄' | '■' | '•' | '●' => '#',
        '·' => '.',
        '…' => '~',
        '−' | '–' | '—' => '-',
        '×' => 'x',
        '≈' | '∼' => '~',
        '≤' => '<',
        '≥' => '>',
        '±' => '+',
        '→' | '▶' => '>',
        '←' => '<',
        '↑' => '^',
        '↓' => 'v',
        '✗' => 'x',
        '✓' => 'v',
        '⚠' => '!',
        '²' => '2',
        '³' => '3',
        '⁴' => '4',
        '°' => 'o',
        'ω' => 'w',
        'μ' | 'µ' => 'u',
        'Δ' => 'D',
        'α' => 'a',
        'θ' => 't',
        'π' => 'p',
        'ν' => 'v',
        'τ' => 't',
        '∞' => 'o',
        c if c.is_ascii() => c,
        _ => '?',
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_locale_decides_and_lc_all_comes_first() {
        assert!(locale_is_utf8(None, None, Some("en_US.UTF-8")));
        assert!(locale_is_utf8(None, Some("C.utf8"), Some("C")));
        assert!(!locale_is_utf8(Some("C"), None, Some("en_US.UTF-8")));
        assert!(!locale_is_utf8(None, None, None));
        assert!(!locale_is_utf8(Some(""), None, Some("POSIX")));
    }

    #[test]
    fn the_views_symbols_have_ascii_stand_ins() {
        let text: String = "N/mm² · ω Δt ✗ ⚠ ┌─┐│ ⣿⠀".chars().map(to_ascii).collect();
        assert_eq!(text, "N/mm2 . w Dt x ! +-+| * ");
    }
}
