//! TOML syntax and schema errors turned into messages that name the key: the
//! dotted key, line and column found from the error's span in the text, and
//! the text with an unknown key set aside so that parsing again finds the
//! next mistake.

use crate::study::error::StudyError;

/// The most mistakes one study file reports (the rest follow once these are fixed).
pub(super) const MAX_REPORTED: usize = 20;

/// The text with the unknown key of `e` blanked out (its line, or a whole
/// unknown `[section]`), so that parsing again finds the next mistake; `None`
/// when `e` is another kind of error, or its key is not the start of a line
/// (an unknown key inside an inline table: blanking the line would hide the
/// key that holds it). Blanked lines keep their length and newline, so
/// later messages keep their line and column.
pub(super) fn set_aside_unknown_key(e: &toml::de::Error, text: &str) -> Option<String> {
    let name = e
        .message()
        .strip_prefix("unknown field `")?
        .split('`')
        .next()?
        .to_string();
    let start = e.span()?.start.min(text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = text[line_start..line_end].trim_start();
    let is_header =
        line.starts_with('[') && line.trim_start_matches('[').trim_start().starts_with(&name);
    let is_key = line
        .strip_prefix(&name)
        .is_some_and(|rest| rest.trim_start().starts_with(['=', '.']));
    let end = if is_header {
        // The section and its keys, up to the next header.
        let mut end = line_end;
        while end < text.len() {
            let next = text[end + 1..]
                .find('\n')
                .map_or(text.len(), |i| end + 1 + i);
            if text[end + 1..next].trim_start().starts_with('[') {
                break;
            }
            end = next;
        }
        end
    } else if is_key {
        line_end
    } else {
        return None;
    };
    let blank: String = text[line_start..end]
        .chars()
        .map(|c| if c == '\n' { '\n' } else { ' ' })
        .collect();
    Some(format!("{}{blank}{}", &text[..line_start], &text[end..]))
}

/// Turns a TOML/serde error into one that names the key, found from the
/// error's span in the text.
/// A required key that is missing is named in full (`shell.E`, `analysis`,
/// `grid.n.to`): serde's span is the table that lacks it.
pub(super) fn parse_error(e: toml::de::Error, text: &str, file: &str) -> StudyError {
    let message = e.message().trim().to_string();
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|m| m.strip_suffix('`'))
        .map(str::to_string);
    let (key, line, column) = match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            let key = match &missing {
                Some(field) => Some(match table_at(text, span.start) {
                    Some(table) => format!("{table}.{field}"),
                    None => field.clone(),
                }),
                None => key_at(text, span.start),
            };
            (key, Some(line), Some(column))
        }
        None => (missing.clone(), None, None),
    };
    StudyError::Parse {
        file: file.to_string(),
        key,
        message: match missing {
            Some(_) => "required, and missing (every key: docs/study-file.md)".to_string(),
            None => message,
        },
        line,
        column,
    }
}

/// The dotted name of the table that starts at a byte offset: a `[section]`
/// header, or an inline table `key = { ... }`; `None` for the document root.
fn table_at(text: &str, offset: usize) -> Option<String> {
    let rest = &text[offset.min(text.len())..];
    if rest.starts_with('[') || rest.starts_with('{') {
        key_at(text, offset)
    } else {
        None
    }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Best-effort dotted key (`shell.h`, `grid.n.to`) at a byte offset: the
/// last `[table]` header before it, the key of its line, and for an inline
/// table the inner key before the offset.
pub(super) fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = &text[line_start..line_end];
    let col = offset - line_start;

    let section = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());

    let trimmed = line.trim_start();
    if trimmed.starts_with('[') {
        return Some(
            trimmed
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string(),
        );
    }
    let mut parts: Vec<String> = section.into_iter().collect();
    let eq = line.find('=');
    match eq {
        Some(eq) if col > eq => {
            parts.push(clean_key(&line[..eq]));
            let before = &line[..col];
            if let Some(brace) = before.rfind('{')
                && let Some(inner_eq) = before.rfind('=')
                && inner_eq > brace
            {
                let seg = &before[..inner_eq];
                let start = seg.rfind([',', '{']).map_or(0, |i| i + 1);
                parts.push(clean_key(&seg[start..]));
            }
        }
        _ => {
            // The span is on the key itself (unknown field) or on a line
            // without `=`: take the identifier at the offset, if any.
            let rest = &line[col..];
            let ident: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '-')
                .collect();
            if !ident.is_empty() {
                parts.push(ident);
            } else if let Some(eq) = eq {
                parts.push(clean_key(&line[..eq]));
            }
        }
    }
    (!parts.is_empty()).then(|| parts.join("."))
}

fn clean_key(s: &str) -> String {
    s.trim().trim_matches('"').to_string()
}
