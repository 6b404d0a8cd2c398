//! The report as a list of blocks, rendered twice: `REPORT.md` (GitHub-style `$…$`
//! math) and a self-contained `index.html` (MathML for the formulas, the PNG figures
//! embedded as data URIs), so that both say the same thing.

use std::fmt::Write as _;
use std::path::Path;

/// One block of the report. Text may hold inline math `$…$` and inline code `` `…` ``.
pub(crate) enum Block {
    /// A section heading (level 1 to 3).
    Heading(u8, String),
    /// A paragraph.
    Para(String),
    /// Display math (LaTeX).
    Math(String),
    /// Figures side by side: file names in the output folder, with captions.
    Figures(Vec<(String, String)>),
    /// A table: header and rows.
    Table(Vec<String>, Vec<Vec<String>>),
}

/// A paragraph from anything that formats.
pub(crate) fn para(s: impl Into<String>) -> Block {
    Block::Para(s.into())
}

/// Display math.
pub(crate) fn math(s: impl Into<String>) -> Block {
    Block::Math(s.into())
}

/// A heading.
pub(crate) fn heading(level: u8, s: impl Into<String>) -> Block {
    Block::Heading(level, s.into())
}

/// One figure.
pub(crate) fn figure(file: &str, caption: impl Into<String>) -> Block {
    Block::Figures(vec![(file.to_string(), caption.into())])
}

/// The Markdown rendering.
pub(crate) fn markdown(blocks: &[Block]) -> String {
    let mut out = String::new();
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(out, "{} {t}\n", "#".repeat(usize::from(*l)));
            }
            Block::Para(t) => {
                let _ = writeln!(out, "{}\n", md_text(t));
            }
            Block::Math(m) => {
                let _ = writeln!(out, "$$\n{m}\n$$\n");
            }
            Block::Figures(figs) => {
                for (file, cap) in figs {
                    let _ = writeln!(out, "![{}]({file})\n\n*{}*\n", strip_math(cap), md_text(cap));
                }
            }
            Block::Table(head, rows) => {
                // a `|` inside a cell (an absolute value, a norm) would end the cell on
                // GitHub: escaped, also inside math and code spans, as GFM requires
                let cells = |r: &[String]| {
                    r.iter().map(|c| md_text(c).replace('|', "\\|")).collect::<Vec<_>>().join(" | ")
                };
                let _ = writeln!(out, "| {} |", cells(head));
                let _ = writeln!(out, "|{}|", vec!["---"; head.len()].join("|"));
                for r in rows {
                    let _ = writeln!(out, "| {} |", cells(r));
                }
                out.push('\n');
            }
        }
    }
    out
}

/// Markdown prose: [`minus_signs`] outside `$…$` math and `` `…` `` code (GitHub's math
/// renderer draws its own minus signs; code keeps what was typed).
fn md_text(t: &str) -> String {
    let mut out = String::new();
    let mut rest = t;
    while let Some(i) = rest.find(['$', '`']) {
        out.push_str(&minus_signs(&rest[..i]));
        let delim = &rest[i..=i];
        match rest[i + 1..].find(delim) {
            Some(j) => {
                out.push_str(&rest[i..i + j + 2]);
                rest = &rest[i + j + 2..];
            }
            None => {
                out.push_str(&rest[i..]);
                rest = "";
            }
        }
    }
    out.push_str(&minus_signs(rest));
    out
}

fn strip_math(s: &str) -> String {
    // alternative text is plain: F_{Gauss} reads F_Gauss
    s.replace('$', "").replace("_{", "_").replace(['{', '}'], "")
}

/// The HTML rendering: one self-contained page. `dir` is where the figures are (read
/// to embed them).
pub(crate) fn html(title: &str, blocks: &[Block], dir: &Path) -> anyhow::Result<String> {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>@font-face{{font-family:'STIX Math';src:url(data:font/otf;base64,{}) format('opentype')}}{STYLE}</style>\n</head>\n<body>\n<main>\n",
        escape(title),
        base64(MATH_FONT)
    );
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(out, "<h{l}>{}</h{l}>", inline(t));
            }
            Block::Para(t) => {
                let _ = writeln!(out, "<p>{}</p>", inline(t));
            }
            Block::Math(m) => {
                let _ = writeln!(out, "<div class=\"math\">{}</div>", mathml(m, true));
            }
            Block::Figures(figs) => {
                out.push_str("<div class=\"figures\">\n");
                for (file, cap) in figs {
                    let bytes = std::fs::read(dir.join(file))
                        .map_err(|e| anyhow::anyhow!("reading {file} to embed it: {e}"))?;
                    let svg = Path::new(file).with_extension("svg");
                    let link = if dir.join(&svg).is_file() {
                        format!(" (<a href=\"{}\">SVG</a>)", svg.display())
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        out,
                        "<figure><img alt=\"{}\" src=\"data:image/png;base64,{}\"><figcaption>{}{link}<br><code>{file}</code></figcaption></figure>",
                        escape(&strip_math(cap).replace('`', "")),
                        base64(&bytes),
                        inline(cap)
                    );
                }
                out.push_str("</div>\n");
            }
            Block::Table(head, rows) => {
                out.push_str("<table>\n<tr>");
                for h in head {
                    let _ = write!(out, "<th>{}</th>", inline(h));
                }
                out.push_str("</tr>\n");
                for r in rows {
                    out.push_str("<tr>");
                    for c in r {
                        let _ = write!(out, "<td>{}</td>", inline(c));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>\n");
            }
        }
    }
    out.push_str("</main>\n</body>\n</html>\n");
    Ok(out)
}

/// The math font the page embeds: STIX Math, with the OpenType `MATH` table browsers
/// stretch brackets and build fractions and radicals from (`assets/LICENSES.md`).
static MATH_FONT: &[u8] = include_bytes!("../../../assets/fonts/STIXMath-Regular.otf");

const STYLE: &str = "body{font-family:system-ui,sans-serif;line-height:1.5;color:#222;background:#fff}\
main{max-width:1100px;margin:2em auto;padding:0 1em}\
h1{border-bottom:2px solid #444}h2{border-bottom:1px solid #aaa;margin-top:2em}\
.math{overflow-x:auto;overflow-y:hidden;padding:.3em 0;margin:.7em 0;font-size:1.1em}\
math{font-family:'STIX Math',math}\
@media print{main{max-width:none;margin:0}.math{overflow:visible;font-size:.95em}figure,.math,tr{break-inside:avoid}h2,h3{break-after:avoid}}\
@media (max-width:900px){.math{font-size:.85em}}\
.figures{display:flex;flex-wrap:wrap;gap:1em}\
figure{margin:0;flex:1 1 240px;max-width:100%}figure img{max-width:100%;border:1px solid #ccc}\
figcaption{font-size:.9em;color:#444}\
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.25em .6em;text-align:left}\
code{background:#f3f3f3;padding:0 .2em}";

/// Inline text: HTML-escaped, with `$…$` as MathML and `` `…` `` as code, `**…**` bold.
fn inline(t: &str) -> String {
    let mut out = String::new();
    let mut rest = t;
    while let Some(i) = rest.find(['$', '`']) {
        out.push_str(&bold(&escape(&minus_signs(&rest[..i]))));
        let delim = &rest[i..=i];
        let after = &rest[i + 1..];
        match after.find(delim) {
            Some(j) => {
                let inner = &after[..j];
                if delim == "$" {
                    out.push_str(&mathml(inner, false));
                } else {
                    let _ = write!(out, "<code>{}</code>", escape(inner));
                }
                rest = &after[j + 1..];
            }
            None => {
                out.push_str(&escape(&rest[i..]));
                rest = "";
            }
        }
    }
    out.push_str(&bold(&escape(&minus_signs(rest))));
    out
}

fn bold(s: &str) -> String {
    let parts: Vec<&str> = s.split("**").collect();
    if parts.len() < 3 || parts.len().is_multiple_of(2) {
        return s.to_string();
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| if i % 2 == 1 { format!("<strong>{p}</strong>") } else { (*p).to_string() })
        .collect()
}

/// Browsers implement only `mathvariant="normal"` (MathML Core): the renderer's bold,
/// double-struck and script letters (`\mathbf y`, `\mathbb E`, `\mathscr N`) would show as
/// plain italics. They become the Unicode mathematical letters, which the math font has.
fn styled_letters(m: String) -> String {
    let mut out = String::with_capacity(m.len());
    let mut rest = m.as_str();
    while let Some(at) = rest.find("<mi mathvariant=\"") {
        out.push_str(&rest[..at]);
        let after = &rest[at + "<mi mathvariant=\"".len()..];
        let (variant, tail) = after.split_once("\">").unwrap_or(("", after));
        let (text, tail) = tail.split_once("</mi>").unwrap_or((tail, ""));
        let mapped: Option<String> = text.chars().map(|c| styled(variant, c)).collect();
        match mapped {
            Some(letters) if variant != "normal" => {
                let _ = write!(out, "<mi>{letters}</mi>");
            }
            _ => {
                let _ = write!(out, "<mi mathvariant=\"{variant}\">{text}</mi>");
            }
        }
        rest = tail;
    }
    out.push_str(rest);
    out
}

/// A thin space after the names of functions and operators (`tr`, `det`, `Cov`, `log`),
/// which the renderer writes as plain identifiers: `tr M`, not `trM`.
fn operator_names(m: String) -> String {
    let mut out = m;
    for name in ["tr", "det", "Cov", "log", "sin", "cos", "diag", "exp"] {
        out = out.replace(
            &format!("<mi>{name}</mi>"),
            &format!("<mi>{name}</mi><mspace width=\"0.1667em\"></mspace>"),
        );
    }
    out
}

/// The end (exclusive byte index) of the element starting at `start` (at its `<`).
fn element_end(s: &str, start: usize) -> Option<usize> {
    let mut depth = 0i32;
    let mut i = start;
    while let Some(rel) = s[i..].find('<') {
        let at = i + rel;
        let close = at + s[at..].find('>')?;
        let tag = &s[at..=close];
        if tag.starts_with("</") {
            depth -= 1;
        } else if !tag.ends_with("/>") {
            depth += 1;
        }
        i = close + 1;
        if depth == 0 {
            return Some(i);
        }
    }
    None
}

/// A superscript on a subscript, `<msup><msub>b s</msub> p</msup>` (what the renderer
/// writes for [`group_sub_sup`]'s `{b_s}^p`, with or without an `<mrow>` around the
/// `<msub>`), becomes `<msubsup>b s p</msubsup>`, so that the two scripts stack.
fn stack_scripts(m: String) -> String {
    let mut out = String::with_capacity(m.len());
    let mut rest = m.as_str();
    while let Some(at) = rest.find("<msup>") {
        let parsed = (|| {
            let first = at + "<msup>".len();
            let (sub_at, wrapped) = if rest[first..].starts_with("<mrow><msub>") {
                (first + "<mrow>".len(), true)
            } else if rest[first..].starts_with("<msub>") {
                (first, false)
            } else {
                return None;
            };
            let sub_end = element_end(rest, sub_at)?;
            let base_end = element_end(rest, sub_at + "<msub>".len())?;
            let after_first = if wrapped {
                rest[sub_end..].starts_with("</mrow>").then_some(sub_end + "</mrow>".len())?
            } else {
                sub_end
            };
            let sup_end = element_end(rest, after_first)?;
            rest[sup_end..].starts_with("</msup>").then(|| {
                let base = &rest[sub_at + "<msub>".len()..base_end];
                let sub = &rest[base_end..sub_end - "</msub>".len()];
                let sup = &rest[after_first..sup_end];
                (format!("<msubsup>{base}{sub}{sup}</msubsup>"), sup_end + "</msup>".len())
            })
        })();
        match parsed {
            Some((stacked, end)) => {
                out.push_str(&rest[..at]);
                out.push_str(&stacked);
                rest = &rest[end..];
            }
            None => {
                out.push_str(&rest[..at + "<msup>".len()]);
                rest = &rest[at + "<msup>".len()..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// Style commands with their argument in braces, `{\mathbf{H}}`, so that a script after
/// them (`\mathbf H^T`) attaches to the styled letter instead of swallowing the style.
fn brace_styles(tex: &str) -> String {
    let mut out = String::with_capacity(tex.len() + 8);
    let mut rest = tex;
    while let Some(at) = rest.find("\\math") {
        let name_len =
            rest[at + 1..].find(|c: char| !c.is_ascii_alphabetic()).map_or(rest.len() - at - 1, |n| n);
        let name = &rest[at + 1..at + 1 + name_len];
        let after = &rest[at + 1 + name_len..];
        let trimmed = after.trim_start();
        let arg_len = if trimmed.starts_with('{') {
            trimmed.find('}').map(|e| e + 1)
        } else {
            trimmed.chars().next().filter(char::is_ascii_alphanumeric).map(char::len_utf8)
        };
        match (["mathbf", "mathbb", "mathscr", "mathcal", "mathrm"].contains(&name), arg_len) {
            (true, Some(len)) => {
                let arg = trimmed[..len].trim_start_matches('{').trim_end_matches('}');
                out.push_str(&rest[..at]);
                let _ = write!(out, "{{\\{name}{{{arg}}}}}");
                rest = &trimmed[len..];
            }
            _ => {
                out.push_str(&rest[..at + 1 + name_len]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// `c` in the mathematical alphabet `variant`, if it has one there.
fn styled(variant: &str, c: char) -> Option<char> {
    let (upper, lower, holes): (u32, Option<u32>, &[(char, char)]) = match variant {
        "bold" => (0x1D400, Some(0x1D41A), &[]),
        "double-struck" => (
            0x1D538,
            Some(0x1D552),
            &[('C', 'ℂ'), ('H', 'ℍ'), ('N', 'ℕ'), ('P', 'ℙ'), ('Q', 'ℚ'), ('R', 'ℝ'), ('Z', 'ℤ')],
        ),
        "script" => (
            0x1D49C,
            None,
            &[('B', 'ℬ'), ('E', 'ℰ'), ('F', 'ℱ'), ('H', 'ℋ'), ('I', 'ℐ'), ('L', 'ℒ'), ('M', 'ℳ'), ('R', 'ℛ')],
        ),
        _ => return None,
    };
    if let Some(&(_, h)) = holes.iter().find(|(from, _)| *from == c) {
        return Some(h);
    }
    match c {
        'A'..='Z' => char::from_u32(upper + (c as u32 - 'A' as u32)),
        'a'..='z' => lower.and_then(|l| char::from_u32(l + (c as u32 - 'a' as u32))),
        _ => None,
    }
}

/// Big operators whose limits the renderer places itself (`\sum_{i=1}^k`).
const LIMIT_OPERATORS: [&str; 6] = ["sum", "prod", "int", "lim", "max", "min"];

/// `base_{sub}^{sup}` with `base_{sub}` grouped, `{base_{sub}}^{sup}`: the renderer nests
/// the superscript inside the subscript otherwise (`Σ_{yy^{-1}}`). (The report writes the
/// subscript first; `^…_…` is left as it is.)
fn group_sub_sup(tex: &str) -> String {
    let c: Vec<char> = tex.chars().collect();
    // the end (exclusive) of the script argument starting at i: a group, a command, or a character
    let arg_end = |i: usize| -> usize {
        match c.get(i) {
            Some('{') => {
                let mut depth = 0;
                for (k, &ch) in c.iter().enumerate().skip(i) {
                    depth += i32::from(ch == '{') - i32::from(ch == '}');
                    if depth == 0 {
                        return k + 1;
                    }
                }
                c.len()
            }
            Some('\\') => i + 1 + c[i + 1..].iter().take_while(|ch| ch.is_ascii_alphabetic()).count().max(1),
            Some(_) => i + 1,
            None => i,
        }
    };
    // the start of the base ending just before i
    let base_start = |i: usize| -> Option<usize> {
        let last = *c.get(i.checked_sub(1)?)?;
        if last == '}' {
            let mut depth = 0;
            for k in (0..i).rev() {
                depth += i32::from(c[k] == '}') - i32::from(c[k] == '{');
                if depth == 0 {
                    return Some(k);
                }
            }
            None
        } else if last.is_ascii_alphabetic() {
            let letters = c[..i].iter().rev().take_while(|ch| ch.is_ascii_alphabetic()).count();
            let start = i - letters;
            if start > 0 && c[start - 1] == '\\' {
                let name: String = c[start..i].iter().collect();
                (!LIMIT_OPERATORS.contains(&name.as_str())).then_some(start - 1)
            } else {
                Some(i - 1)
            }
        } else if last.is_alphanumeric() {
            Some(i - 1)
        } else {
            None
        }
    };
    let mut wraps: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if c[i] == '_' && (i == 0 || c[i - 1] != '\\') {
            let sub_end = arg_end(i + 1);
            if c.get(sub_end) == Some(&'^')
                && let Some(start) = base_start(i)
            {
                wraps.push((start, sub_end));
            }
            i = sub_end.max(i + 1);
            continue;
        }
        i += 1;
    }
    if wraps.is_empty() {
        return tex.to_string();
    }
    let mut out = String::with_capacity(tex.len() + 2 * wraps.len());
    let mut w = wraps.iter().peekable();
    for (k, &ch) in c.iter().enumerate() {
        if w.peek().is_some_and(|&&(s, _)| s == k) {
            out.push('{');
        }
        out.push(ch);
        if let Some(&&(_, e)) = w.peek()
            && e == k + 1
        {
            out.push('}');
            w.next();
        }
    }
    out
}

/// Commands the MathML renderer does not know, and the ones it renders the same.
const TEX_SYNONYMS: [(&str, &str); 4] =
    [("le", "leq"), ("ge", "geq"), ("dots", "ldots"), ("mathcal", "mathscr")];

/// `latex` with every command of [`TEX_SYNONYMS`] replaced by its synonym (a command is
/// a backslash and the letters after it, so `\left` is not `\le`).
fn normalise_tex(latex: &str) -> String {
    let mut out = String::with_capacity(latex.len() + 8);
    let mut rest = latex;
    while let Some(at) = rest.find('\\') {
        out.push_str(&rest[..at]);
        let after = &rest[at + 1..];
        let name_len = after.find(|c: char| !c.is_ascii_alphabetic()).unwrap_or(after.len());
        let name = &after[..name_len];
        let name = TEX_SYNONYMS.iter().find(|(from, _)| *from == name).map_or(name, |(_, to)| to);
        out.push('\\');
        out.push_str(name);
        // a lone backslash-symbol (`\{`, `\\`): keep the symbol with it
        let skip = if name_len == 0 { after.chars().next().map_or(0, char::len_utf8) } else { name_len };
        out.push_str(&after[name_len..skip.max(name_len)]);
        rest = &after[skip.max(name_len)..];
    }
    out.push_str(rest);
    out
}

/// The MathML of `latex`; what the renderer cannot parse comes out as
/// `<code class="tex-error">`, which [`super::verify`] refuses.
fn mathml(latex: &str, block: bool) -> String {
    let style = if block { latex2mathml::DisplayStyle::Block } else { latex2mathml::DisplayStyle::Inline };
    let tex = group_sub_sup(&brace_styles(&normalise_tex(latex)))
        .replace("''", "\u{2033}")
        .replace('\'', "\u{2032}");
    match latex2mathml::latex_to_mathml(&tex, style) {
        // the renderer writes the hyphen-minus it was given; a browser draws it as a
        // hyphen, so operators and negative numbers get the minus sign U+2212
        // and a bare bracket (not `\left`/`\right`, not a matrix's) keeps the size of its
        // text instead of stretching to the height of the whole row, with a fence's spacing
        Ok(m) if !m.contains("PARSE ERROR") => {
            stack_scripts(operator_names(styled_letters(tidy_operators(&m))))
        }
        _ => format!("<code class=\"tex-error\">{}</code>", escape(latex)),
    }
}

/// The renderer's operators as a reader expects them: minus signs, fences that keep
/// their size, signs without spaces, bars that hug.
fn tidy_operators(m: &str) -> String {
    m.replace("<mo>-</mo>", "<mo>\u{2212}</mo>")
        .replace("<mn>-", "<mn>\u{2212}")
        .replace("<mo>(</mo>", "<mo stretchy=\"false\" form=\"prefix\">(</mo>")
        .replace("<mo>)</mo>", "<mo stretchy=\"false\" form=\"postfix\">)</mo>")
        .replace("<mo>[</mo>", "<mo stretchy=\"false\" form=\"prefix\">[</mo>")
        .replace("<mo>]</mo>", "<mo stretchy=\"false\" form=\"postfix\">]</mo>")
        // a minus after an opening bracket, a comma or a relation is a sign, not a
        // subtraction: no space on its sides
        .replace(">(</mo><mo>\u{2212}</mo>", ">(</mo><mo form=\"prefix\">\u{2212}</mo>")
        .replace(">[</mo><mo>\u{2212}</mo>", ">[</mo><mo form=\"prefix\">\u{2212}</mo>")
        .replace("<mo>,</mo><mo>\u{2212}</mo>", "<mo>,</mo><mo form=\"prefix\">\u{2212}</mo>")
        .replace("<mo>=</mo><mo>\u{2212}</mo>", "<mo>=</mo><mo form=\"prefix\">\u{2212}</mo>")
        // norm and absolute-value bars hug what they enclose
        .replace("<mo>\u{2016}</mo>", "<mo lspace=\"0\" rspace=\"0\">\u{2016}</mo>")
        .replace("<mo>\u{2225}</mo>", "<mo lspace=\"0\" rspace=\"0\">\u{2016}</mo>")
        .replace("<mo>|</mo>", "<mo lspace=\"0\" rspace=\"0\">|</mo>")
}

/// Prose with the minus sign U+2212 for the hyphen-minus of a negative number: a `-`
/// that starts a word (after a space, an opening bracket, `=`, `,`, `/` or at the start)
/// and is followed by a digit or by `.` and a digit. Hyphens inside words (`x-axis`,
/// `p1q2-camera`) and ranges (`2-3`) are left alone.
pub(crate) fn minus_signs(s: &str) -> String {
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len() + 8);
    for (i, &c) in chars.iter().enumerate() {
        let starts_word = i == 0 || matches!(chars[i - 1], ' ' | '(' | '[' | '=' | ',' | '/' | '\u{a0}');
        let digit = |k: usize| chars.get(k).is_some_and(char::is_ascii_digit);
        let number = digit(i + 1) || (chars.get(i + 1) == Some(&'.') && digit(i + 2));
        out.push(if c == '-' && starts_word && number { '\u{2212}' } else { c });
    }
    times_and_powers(&out)
}

/// Prose numbers typeset: `4.4e-16` as `4.4 × 10⁻¹⁶` and `3x3` as `3×3` (a digit, `x`,
/// a digit, not inside a word), so that numbers do not break at a hyphen when printed.
fn times_and_powers(s: &str) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let c: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len() + 8);
    let mut i = 0;
    while i < c.len() {
        let prev_word = i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
        if c[i].is_ascii_digit() && !prev_word {
            // a number: digits, optional fraction, then maybe an exponent or `x` and digits
            let mut j = i;
            while j < c.len()
                && (c[j].is_ascii_digit() || (c[j] == '.' && c.get(j + 1).is_some_and(char::is_ascii_digit)))
            {
                j += 1;
            }
            let mantissa: String = c[i..j].iter().collect();
            let sign = matches!(c.get(j + 1), Some('-' | '+'));
            let digits_at = j + 1 + usize::from(sign);
            let exp_len = c[digits_at.min(c.len())..].iter().take_while(|d| d.is_ascii_digit()).count();
            let word_ends = |k: usize| c.get(k).is_none_or(|ch| !ch.is_alphanumeric() && *ch != '_');
            if c.get(j) == Some(&'e') && exp_len > 0 && word_ends(digits_at + exp_len) {
                out.push_str(&mantissa);
                out.push_str(" × 10");
                if c[j + 1] == '-' {
                    out.push('⁻');
                }
                for d in &c[digits_at..digits_at + exp_len] {
                    out.push(SUP[d.to_digit(10).unwrap_or(0) as usize]);
                }
                i = digits_at + exp_len;
                continue;
            }
            if c.get(j) == Some(&'x') && c.get(j + 1).is_some_and(char::is_ascii_digit) {
                let k = j + 1 + c[j + 1..].iter().take_while(|d| d.is_ascii_digit()).count();
                if word_ends(k) {
                    out.push_str(&mantissa);
                    out.push('×');
                    out.extend(&c[j + 1..k]);
                    i = k;
                    continue;
                }
            }
            out.push_str(&mantissa);
            i = j;
            continue;
        }
        out.push(c[i]);
        i += 1;
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Standard base64 (RFC 4648) with padding.
pub(crate) fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], chunk.get(1).copied().unwrap_or(0), chunk.get(2).copied().unwrap_or(0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(char::from(A[((n >> (18 - 6 * k)) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subscripts_then_superscripts_are_grouped() {
        assert_eq!(group_sub_sup("\\Sigma_{yy}^{-1} + w_0^T + x_i"), "{\\Sigma_{yy}}^{-1} + {w_0}^T + x_i");
        assert_eq!(group_sub_sup("\\sum_{i=1}^k y_i"), "\\sum_{i=1}^k y_i");
        assert_eq!(group_sub_sup("{A}_1^2"), "{{A}_1}^2");
        assert!(
            !mathml("\\Sigma_{yy}^{-1}", false).contains("<msub><mi mathvariant=\"normal\">Σ</mi><msup>")
        );
    }

    #[test]
    fn scripts_stack_styles_hold_and_operators_breathe() {
        let m = mathml("\\Sigma_{yy}^{-1} \\mathbf H^T \\operatorname{tr} M", false);
        assert!(m.contains("<msubsup><mi mathvariant=\"normal\">Σ</mi>"), "{m}");
        assert!(m.contains("<msup><mrow><mi>𝐇</mi></mrow>") || m.contains("<msup><mi>𝐇</mi>"), "{m}");
        assert!(m.contains("<mi>tr</mi><mspace"), "{m}");
        assert_eq!(brace_styles("\\mathbf H^T + \\mathbb{E}[x]"), "{\\mathbf{H}}^T + {\\mathbb{E}}[x]");
    }

    #[test]
    fn styled_letters_are_unicode_letters() {
        let m = mathml("\\mathbb{E}[\\mathbf y] \\in \\mathbb R, \\mathcal N", false);
        for letter in ["𝔼", "𝐲", "ℝ", "𝒩"] {
            assert!(m.contains(letter), "{letter} in {m}");
        }
        assert!(!m.contains("double-struck") && !m.contains("\"bold\""));
    }

    #[test]
    fn negative_numbers_get_minus_signs_and_hyphens_stay() {
        assert_eq!(
            minus_signs("-8 and (-0.5, -.25) = -3"),
            "\u{2212}8 and (\u{2212}0.5, \u{2212}.25) = \u{2212}3"
        );
        assert_eq!(minus_signs("x-axis, p1q2-2.png, 2-3, a - b, --5"), "x-axis, p1q2-2.png, 2-3, a - b, --5");
        assert_eq!(
            minus_signs("gap 4.4e-16, 1e9; a 3x3 or 256x256 image, p1q2x3, 0x1f"),
            "gap 4.4 × 10⁻¹⁶, 1 × 10⁹; a 3×3 or 256×256 image, p1q2x3, 0x1f"
        );
        assert_eq!(minus_signs("v1e-3 and 2e-3a"), "v1e-3 and 2e-3a");
        assert_eq!(md_text("-1 `-1` $-1$ -1"), "\u{2212}1 `-1` $-1$ \u{2212}1");
        assert!(mathml("a - 1 = -2", false).contains("<mo>\u{2212}</mo>"));
        assert!(!mathml("a - 1 = -2", false).contains(">-<"));
    }

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn unsupported_commands_become_their_synonyms() {
        assert_eq!(
            normalise_tex(r"a \le b \ge c, y_0, \dots, \mathcal N"),
            r"a \leq b \geq c, y_0, \ldots, \mathscr N"
        );
        // \left is not \le, \leq stays, symbols after a backslash stay
        assert_eq!(normalise_tex(r"\left( \leq \{ \\ \right)"), r"\left( \leq \{ \\ \right)");
        for tex in [
            r"\mathcal N(\mu, \Sigma)",
            r"x \le y",
            r"a_1, \dots, a_n",
            r"\begin{bmatrix} 1 & 2 \\ 3 & 4 \end{bmatrix}",
        ] {
            let m = mathml(tex, false);
            assert!(!m.contains("tex-error") && !m.contains("PARSE ERROR"), "{tex}: {m}");
        }
        assert!(mathml(r"\undefinedcommand", false).contains("tex-error"));
    }

    #[test]
    fn inline_math_code_and_escapes() {
        let h = inline("a < b, `x & y`, $x^2$ and **bold**");
        assert!(h.contains("a &lt; b") && h.contains("<code>x &amp; y</code>") && h.contains("<math"));
        assert!(h.contains("<strong>bold</strong>"));
        // an unmatched delimiter is kept as text
        assert_eq!(inline("costs $5"), "costs $5");
    }
}
