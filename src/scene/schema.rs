//! The keys of a scene's specification, one list per scene: each key's dotted path, unit,
//! default, check (in words and as a machine check), the explorer's label and group, and a
//! line of help. That list is the single source which validation ([`Field::verify`] and its
//! messages), `--set` (the known keys), the explorer's rows and the preset reference in
//! docs/presets.md ([`markdown`]) read.

/// One preset key: its dotted path, unit, default, check, the explorer's label and group, and
/// its help. Build it with [`field`] and the `const` setters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// Dotted TOML path, e.g. `geometry.thickness`; an array index is written `<i>`
    /// (`bodies.<i>.mesh.radius`).
    pub key: &'static str,
    /// Unit, empty when dimensionless or not a number (e.g. `mm`, `N/mm²`, `rad`).
    pub unit: &'static str,
    /// The value the key takes when left out.
    pub default: DefaultValue,
    /// The allowed values: a machine check, or the words of a rule checked in code.
    pub check: Check,
    /// A further rule that involves other keys (checked in code), in words after the
    /// check's: `< arm_width`, `> t_p1`; empty when none.
    pub rule: &'static str,
    /// The explorer's symbol for the key (the paper's notation, `L_e`, `m_r`); empty when the
    /// explorer does not show the key.
    pub label: &'static str,
    /// The section the key belongs to: the explorer's group heading and the docs' table.
    pub group: &'static str,
    /// What the key is, in one line.
    pub help: &'static str,
}

/// The value a key takes when left out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DefaultValue {
    /// None: the key must be given (within its table or variant).
    Required,
    /// A number, in the key's unit.
    Num(f64),
    /// An integer.
    Int(i64),
    /// `true` or `false`.
    Flag(bool),
    /// A string (an enum's name: `"bdf2"`).
    Str(&'static str),
    /// Computed or left absent, in words: `the tip, L_e`.
    Text(&'static str),
}

/// What a key allows. The numeric checks are made by [`Field::verify`] (every number must
/// also be finite); [`Check::OneOf`] and [`Check::Boolean`] by the value's type, and
/// [`Check::Code`] in code.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Check {
    /// Any finite number.
    Finite,
    /// A finite number above the bound.
    Above(f64),
    /// A finite number at or above the bound.
    AtLeast(f64),
    /// A number in an interval.
    Range(Bound, Bound),
    /// An integer in `lo..=hi`.
    Integers(usize, usize),
    /// Three finite numbers `[x, y, z]`.
    Vector,
    /// One of the strings.
    OneOf(&'static [&'static str]),
    /// `true` or `false`.
    Boolean,
    /// Checked in code (or by the value's type): the allowed values in words.
    Code(&'static str),
}

/// One end of a [`Check::Range`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    pub value: f64,
    /// Whether the end belongs to the interval.
    pub closed: bool,
    /// How the end is written (`π/2`); empty for the number itself.
    pub name: &'static str,
}

/// The closed end `value`.
pub const fn closed(value: f64) -> Bound {
    Bound {
        value,
        closed: true,
        name: "",
    }
}

/// The open end `value`.
pub const fn open(value: f64) -> Bound {
    Bound {
        value,
        closed: false,
        name: "",
    }
}

impl Bound {
    /// The same end, written `name`.
    pub const fn named(self, name: &'static str) -> Bound {
        Bound { name, ..self }
    }

    fn text(&self) -> String {
        if self.name.is_empty() {
            format!("{}", self.value)
        } else {
            self.name.to_string()
        }
    }
}

/// A required key of `group` with its unit and check, no label and no help yet.
pub const fn field(
    group: &'static str,
    key: &'static str,
    unit: &'static str,
    check: Check,
) -> Field {
    Field {
        key,
        unit,
        default: DefaultValue::Required,
        check,
        rule: "",
        label: "",
        group,
        help: "",
    }
}

impl Field {
    /// The same key with the default `default`.
    pub const fn or(self, default: DefaultValue) -> Field {
        Field { default, ..self }
    }

    /// The same key with a further rule, checked in code.
    pub const fn rule(self, rule: &'static str) -> Field {
        Field { rule, ..self }
    }

    /// The same key, shown in the explorer as `label`.
    pub const fn label(self, label: &'static str) -> Field {
        Field { label, ..self }
    }

    /// The same key with its help line.
    pub const fn help(self, help: &'static str) -> Field {
        Field { help, ..self }
    }

    /// The allowed values in words: the check's, then the rule (`> 0, < arm_width`).
    pub fn allowed(&self) -> String {
        let words = self.check.words();
        if self.rule.is_empty() {
            words
        } else {
            format!("{words}, {}", self.rule)
        }
    }

    /// "allowed; default …, in unit", for messages and the explorer.
    pub fn describe(&self) -> String {
        let mut s = self.allowed();
        if let Some(d) = self.default.text() {
            s.push_str("; default ");
            s.push_str(&d);
        }
        if !self.unit.is_empty() {
            s.push_str(", in ");
            s.push_str(self.unit);
        }
        s
    }

    /// Checks `value` against the machine check; the violation names the allowed values with
    /// the unit (`> 0 mm`) and quotes the value. Checks made elsewhere (by the value's type or
    /// in code) pass, and so does a value of another kind than the check's.
    pub fn verify(&self, value: Value) -> Result<(), Violation> {
        let unit = |words: String| {
            if self.unit.is_empty() {
                words
            } else {
                format!("{words} {}", self.unit)
            }
        };
        let fail = |allowed: String, got: String| Err(Violation { allowed, got });
        match (self.check, value) {
            (Check::Finite | Check::Above(_) | Check::AtLeast(_), Value::Float(x))
                if !x.is_finite() =>
            {
                fail("finite".into(), fmt_f64(x))
            }
            (Check::Above(lo), Value::Float(x)) if x <= lo => {
                fail(unit(self.check.words()), fmt_f64(x))
            }
            (Check::AtLeast(lo), Value::Float(x)) if x < lo => {
                fail(unit(self.check.words()), fmt_f64(x))
            }
            (Check::Range(lo, hi), Value::Float(x)) => {
                let above = if lo.closed {
                    x >= lo.value
                } else {
                    x > lo.value
                };
                let below = if hi.closed {
                    x <= hi.value
                } else {
                    x < hi.value
                };
                if above && below {
                    Ok(())
                } else {
                    fail(unit(self.check.words()), fmt_f64(x))
                }
            }
            (Check::Integers(lo, hi), Value::Int(n))
                if !usize::try_from(n).is_ok_and(|n| (lo..=hi).contains(&n)) =>
            {
                fail(format!("in {lo}..={hi}"), n.to_string())
            }
            (Check::Vector, Value::Vector(v)) if !v.iter().all(|x| x.is_finite()) => {
                let got: Vec<String> = v.iter().map(|&x| fmt_f64(x)).collect();
                fail(self.check.words(), format!("[{}]", got.join(", ")))
            }
            _ => Ok(()),
        }
    }

    /// The violation of the cross-key [`Field::rule`], the other key's value `bound` written
    /// in: `> t_p1 = 1.5 s`.
    pub fn rule_violation(&self, bound: f64, got: f64) -> Violation {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        Violation {
            allowed: format!("{} = {}{unit}", self.rule, fmt_f64(bound)),
            got: fmt_f64(got),
        }
    }
}

/// A value to check, as a preset holds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value<'a> {
    Float(f64),
    Int(i64),
    Vector(&'a [f64]),
}

/// Why a value fails its key's check: the allowed values (with the unit) and the value as
/// quoted in `'key' must be ALLOWED, got GOT`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Violation {
    pub allowed: String,
    pub got: String,
}

impl Check {
    /// The allowed values in words: `> 0`, `in [0, 0.5)`, `an integer in 1..=1000`.
    pub fn words(&self) -> String {
        match *self {
            Check::Finite => "finite".into(),
            Check::Above(lo) => format!("> {lo}"),
            Check::AtLeast(lo) => format!("≥ {lo}"),
            Check::Range(lo, hi) => format!(
                "in {}{}, {}{}",
                if lo.closed { '[' } else { '(' },
                lo.text(),
                hi.text(),
                if hi.closed { ']' } else { ')' }
            ),
            Check::Integers(lo, hi) => format!("an integer in {lo}..={hi}"),
            Check::Vector => "three finite numbers".into(),
            Check::OneOf(options) => {
                let quoted: Vec<String> = options.iter().map(|o| format!("\"{o}\"")).collect();
                match quoted.split_last() {
                    Some((last, [])) => last.clone(),
                    Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
                    None => String::new(),
                }
            }
            Check::Boolean => "true or false".into(),
            Check::Code(words) => words.into(),
        }
    }
}

impl DefaultValue {
    /// The default as written in messages and the docs; `None` for a required key.
    pub fn text(&self) -> Option<String> {
        match *self {
            DefaultValue::Required => None,
            DefaultValue::Num(x) => Some(short(x)),
            DefaultValue::Int(n) => Some(n.to_string()),
            DefaultValue::Flag(b) => Some(b.to_string()),
            DefaultValue::Str(s) => Some(format!("\"{s}\"")),
            DefaultValue::Text(t) => Some(t.into()),
        }
    }
}

/// The path segment [`Field`] keys use for an array index.
pub const INDEX: &str = "<i>";

/// The entry of a dotted key in `fields`, if the key exists. Numeric path segments (array
/// indices, `bodies.0.name`) match `<i>`.
pub fn field_doc<'a>(fields: &'a [Field], key: &str) -> Option<&'a Field> {
    let generic = doc_key(key);
    fields.iter().find(|f| f.key == generic)
}

/// `key` with every all-digit segment replaced by `<i>`: `bodies.0.mesh` → `bodies.<i>.mesh`.
pub fn doc_key(key: &str) -> String {
    key.split('.')
        .map(|part| if is_index(part) { INDEX } else { part })
        .collect::<Vec<_>>()
        .join(".")
}

/// Whether a dotted-path segment is an array index (all digits).
pub fn is_index(part: &str) -> bool {
    !part.is_empty() && part.bytes().all(|b| b.is_ascii_digit())
}

/// Formats a float for messages: shortest round-trip form, `1e-9`, `-0.1`, `2.0`, `NaN`.
pub fn fmt_f64(x: f64) -> String {
    format!("{x:?}")
}

/// A number in at most six significant digits, the shortest way (`0.666667`, `0.000265`,
/// `1e-9`): how the explorer and the docs show values.
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let exact = format!("{x}");
    if exact.len() <= 8 {
        return exact;
    }
    let magnitude = x.abs().log10().floor() as i32;
    if (-3..6).contains(&magnitude) {
        let decimals = (5 - magnitude).max(0) as usize;
        let s = format!("{x:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        return s;
    }
    let s = format!("{x:.5e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{e}")
        }
        None => s,
    }
}

/// The preset reference of `fields` as Markdown: one table per group, in order, with each
/// key's unit, default, allowed values and help (docs/presets.md holds this text between
/// `<!-- schema:SCENE begin -->` and `<!-- schema:SCENE end -->`).
pub fn markdown(fields: &[Field]) -> String {
    let cell = |s: &str| s.replace('|', "\\|");
    let mut out = String::new();
    let mut group = None;
    for f in fields {
        if group != Some(f.group) {
            group = Some(f.group);
            if !out.is_empty() {
                out.push('\n');
            }
            out.push_str(&format!(
                "**{}**\n\n| key | unit | default | allowed | help |\n|---|---|---|---|---|\n",
                f.group
            ));
        }
        let default = f.default.text().unwrap_or_else(|| "required".into());
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            f.key,
            cell(f.unit),
            cell(&default),
            cell(&f.allowed()),
            cell(f.help)
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Field = field("Geometry", "geometry.thickness", "mm", Check::Above(0.0))
        .or(DefaultValue::Num(0.1))
        .rule("< arm_width")
        .label("t0")
        .help("shell thickness");

    #[test]
    fn checks_name_the_allowed_values_with_the_unit() {
        let v = |f: &Field, x: f64| f.verify(Value::Float(x)).map_err(|e| (e.allowed, e.got));
        assert_eq!(v(&T, 0.2), Ok(()));
        assert_eq!(v(&T, 0.0), Err(("> 0 mm".into(), "0.0".into())));
        assert_eq!(v(&T, f64::INFINITY), Err(("finite".into(), "inf".into())));
        let nu = field("Material", "nu", "", Check::Range(closed(0.0), open(0.5)));
        assert_eq!(v(&nu, 0.5), Err(("in [0, 0.5)".into(), "0.5".into())));
        assert_eq!(v(&nu, f64::NAN), Err(("in [0, 0.5)".into(), "NaN".into())));
        let angle = field(
            "Field",
            "a",
            "rad",
            Check::Range(
                closed(0.0),
                closed(std::f64::consts::FRAC_PI_2).named("π/2"),
            ),
        );
        assert_eq!(
            v(&angle, 2.0),
            Err(("in [0, π/2] rad".into(), "2.0".into()))
        );
        let n = field("Mesh", "n", "", Check::Integers(1, 10));
        assert_eq!(
            n.verify(Value::Int(0)).unwrap_err().allowed,
            "in 1..=10".to_string()
        );
        assert!(n.verify(Value::Int(10)).is_ok());
        let c = field("Body", "c", "mm", Check::Vector);
        let e = c.verify(Value::Vector(&[0.0, f64::NAN, 1.0])).unwrap_err();
        assert_eq!(
            (e.allowed.as_str(), e.got.as_str()),
            ("three finite numbers", "[0.0, NaN, 1.0]")
        );
    }

    #[test]
    fn descriptions_join_check_rule_default_and_unit() {
        assert_eq!(T.allowed(), "> 0, < arm_width");
        assert_eq!(T.describe(), "> 0, < arm_width; default 0.1, in mm");
        let kind = field("Load", "k", "", Check::OneOf(&["shear", "moment"]));
        assert_eq!(kind.describe(), "\"shear\" or \"moment\"");
        let d = field(
            "Mesh",
            "d",
            "",
            Check::OneOf(&["right", "left", "alternate"]),
        )
        .or(DefaultValue::Str("alternate"));
        assert_eq!(
            d.describe(),
            "\"right\", \"left\" or \"alternate\"; default \"alternate\""
        );
        assert_eq!(T.rule_violation(2.0, 3.0).allowed, "< arm_width = 2.0 mm");
    }

    #[test]
    fn markdown_has_a_table_per_group() {
        let fields = [
            T,
            field("Material", "material.x", "", Check::Finite).help("a | b"),
        ];
        let md = markdown(&fields);
        assert!(md.starts_with("**Geometry**\n\n| key |"), "{md}");
        assert!(
            md.contains("| `geometry.thickness` | mm | 0.1 | > 0, < arm_width | shell thickness |")
        );
        assert!(md.contains("\n\n**Material**\n\n"), "{md}");
        assert!(
            md.contains("| `material.x` |  | required | finite | a \\| b |"),
            "{md}"
        );
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short(0.0375), "0.0375");
        assert_eq!(short(2.0 / 3.0), "0.666667");
        assert_eq!(short(1e-9), "1e-9");
        assert_eq!(short(2.65e-4), "0.000265");
        assert_eq!(short(std::f64::consts::FRAC_PI_6), "0.523599");
        assert_eq!(short(62.9), "62.9");
        assert_eq!(short(1.234_567_8e-7), "1.23457e-7");
    }
}
