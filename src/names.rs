//! Names a user may misspell (keys, materials, layers): the closest valid one, for "did you mean",
//! values quoted short in messages, and names percent-encoded in URIs decoded.

/// The most characters of a value a message quotes; longer values are cut with an ellipsis.
pub const QUOTE_MAX: usize = 60;

/// `value` as a message quotes it: whole when short, else its first [`QUOTE_MAX`] characters and
/// an ellipsis with the full length, so that a message stays a line however long the input; its
/// control characters escaped ([`printable`]), so that none reaches a terminal raw.
pub fn quote(value: &str) -> String {
    match value.char_indices().nth(QUOTE_MAX) {
        None => printable(value),
        Some((end, _)) => format!("{}… ({} characters)", printable(&value[..end]), value.chars().count()),
    }
}

/// `text` as a message shows it: every run of more than twice [`QUOTE_MAX`] characters without a
/// space (a value, a path, a name from a file) cut as [`quote`] cuts, and control characters
/// escaped ([`printable`]). The last guard of what reaches a terminal or a page.
pub fn shortened(text: &str) -> String {
    let mut out = String::with_capacity(text.len().min(4096));
    let mut run = String::new();
    let flush = |run: &mut String, out: &mut String| {
        match run.chars().count() > 2 * QUOTE_MAX {
            true => out.push_str(&quote(run)),
            false => out.push_str(&printable(run)),
        }
        run.clear();
    };
    for c in text.chars() {
        if c.is_whitespace() {
            flush(&mut run, &mut out);
            out.push_str(&printable(&c.to_string()));
        } else {
            run.push(c);
        }
    }
    flush(&mut run, &mut out);
    out
}

/// `text` with every control character but the line break escaped as Rust writes it (`\u{1b}`,
/// `\t`): an escape sequence in a file name or a value (a terminal title, a screen clear, a NUL)
/// is shown, not obeyed.
pub fn printable(text: &str) -> String {
    if !text.chars().any(|c| c.is_control() && c != '\n') {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            '\n' => out.push('\n'),
            c if c.is_control() => out.extend(c.escape_default()),
            c => out.push(c),
        }
    }
    out
}

/// `s` with its `%XX` escapes decoded (a `%` not followed by two hex digits kept as it is), and
/// `+` read as a space where `plus_is_space` (HTML form encoding, as in query strings; a URI's
/// path keeps its `+`). Bytes that do not make UTF-8 become U+FFFD.
pub fn percent_decode(s: &str, plus_is_space: bool) -> String {
    let b = s.as_bytes();
    let hex = |i: usize| b.get(i).and_then(|&c| (c as char).to_digit(16));
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match (b[i], hex(i + 1), hex(i + 2)) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
            (b'+', _, _) if plus_is_space => out.push(b' '),
            (c, _, _) => out.push(c),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The closest of `names` to `name` by edit distance, if it is close enough to be a typo.
pub fn closest_name<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    /// Edit distance with adjacent transpositions counted as one edit (optimal string alignment,
    /// Damerau 1964): "rde" is one edit from "red".
    fn edit_distance(a: &str, b: &str) -> usize {
        let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
        let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
        for (i, row) in d.iter_mut().enumerate() {
            row[0] = i;
        }
        for (j, v) in d[0].iter_mut().enumerate() {
            *v = j;
        }
        for i in 1..=a.len() {
            for j in 1..=b.len() {
                let cost = usize::from(a[i - 1] != b[j - 1]);
                let mut v = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    v = v.min(d[i - 2][j - 2] + 1);
                }
                d[i][j] = v;
            }
        }
        d[a.len()][b.len()]
    }
    // Two names of which one is more than twice as long as the other are more edits apart than
    // the limit below allows: they are skipped unmeasured, since measuring costs the product of
    // their lengths (and a name of megabytes would cost gigabytes).
    let len = name.chars().count();
    names
        .filter(|n| {
            let m = n.chars().count();
            m <= 2 * len.max(1) && len <= 2 * m.max(1)
        })
        .map(|n| (edit_distance(name, n), n))
        .filter(|&(d, n)| d <= (n.chars().count().max(name.chars().count()) / 2).max(1))
        .min()
        .map(|(_, n)| n)
}
