//! A small XML tree with line numbers, read with quick-xml: what the importers walk. Comments,
//! the declaration, the DOCTYPE and processing instructions are skipped; text is unescaped.
//!
//! May use: nothing outside [`crate::import`].

use super::ImportError;
use quick_xml::events::Event;

/// One element: its local name (namespace prefix dropped), attributes, children, text and
/// the 1-based line of its start tag.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    pub name: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub text: String,
    pub line: usize,
}

impl Element {
    /// The attribute `key`.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The children named `name`.
    pub fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// The first child named `name`.
    pub fn first(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
}

/// 1-based line of byte `offset` of `text`.
fn line_of(text: &str, offset: usize) -> usize {
    let offset = offset.min(text.len());
    1 + text.as_bytes()[..offset]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// The root element of `text`; `file` names it in errors.
pub fn parse(file: &str, text: &str) -> Result<Element, ImportError> {
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().trim_text(true);
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            ImportError::new(
                file,
                line_of(text, reader.buffer_position() as usize),
                format!("not well-formed XML: {e}"),
            )
        })?;
        // the start of the tag: past the white space before it
        let start = before
            + text[before.min(text.len())..]
                .find(|c: char| !c.is_whitespace())
                .unwrap_or(0);
        let line = line_of(text, start);
        let element = |e: &quick_xml::events::BytesStart| -> Result<Element, ImportError> {
            let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
            let mut attributes = Vec::new();
            for a in e.attributes() {
                let a = a.map_err(|err| {
                    ImportError::new(file, line, format!("bad attribute in <{name}>: {err}"))
                })?;
                let key = String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned();
                let value = a
                    .normalized_value(quick_xml::XmlVersion::Explicit1_0)
                    .map_err(|err| {
                        ImportError::new(file, line, format!("bad attribute {key}: {err}"))
                    })?
                    .into_owned();
                attributes.push((key, value));
            }
            Ok(Element {
                name,
                attributes,
                children: Vec::new(),
                text: String::new(),
                line,
            })
        };
        match event {
            Event::Start(e) => stack.push(element(&e)?),
            Event::Empty(e) => {
                let el = element(&e)?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => root = Some(el),
                }
            }
            Event::End(_) => {
                let el = stack.pop().expect("quick-xml matches end tags");
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => root = Some(el),
                }
            }
            Event::Text(t) => {
                if let Some(top) = stack.last_mut() {
                    let s = t
                        .decode()
                        .map_err(|e| ImportError::new(file, line, format!("bad text: {e}")))?;
                    if !top.text.is_empty() {
                        top.text.push(' ');
                    }
                    top.text.push_str(&s);
                }
            }
            Event::CData(t) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&String::from_utf8_lossy(&t));
                }
            }
            Event::GeneralRef(r) => {
                if let Some(top) = stack.last_mut() {
                    let name = String::from_utf8_lossy(&r).into_owned();
                    let c = match name.as_str() {
                        "amp" => "&",
                        "lt" => "<",
                        "gt" => ">",
                        "quot" => "\"",
                        "apos" => "'",
                        _ => "?",
                    };
                    top.text.push_str(c);
                }
            }
            Event::Eof => break,
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
        }
    }
    root.ok_or_else(|| ImportError::new(file, 1, "no root element"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_carry_their_lines_attributes_and_text() {
        let text = "<?xml version=\"1.0\"?>\n<!-- c -->\n<a x=\"1 &amp; 2\">\n  <b>one,\n two</b>\n  <c/>\n</a>\n";
        let root = parse("t.xml", text).unwrap();
        assert_eq!(root.name, "a");
        assert_eq!(root.line, 3);
        assert_eq!(root.attr("x"), Some("1 & 2"));
        let b = root.first("b").unwrap();
        assert_eq!(b.line, 4);
        assert!(b.text.contains("one,") && b.text.contains("two"));
        assert_eq!(root.first("c").unwrap().line, 6);
    }

    #[test]
    fn malformed_xml_is_an_error_with_a_line() {
        let e = parse("t.xml", "<a>\n<b>\n</a>").unwrap_err();
        assert_eq!(e.file, "t.xml");
        assert!(e.message.contains("XML"), "{e}");
    }
}
