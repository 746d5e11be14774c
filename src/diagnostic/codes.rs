//! The table of front-end diagnostic codes.
//!
//! The doc comment of each constant is that code's page (`## What it
//! means`, `## Example`, `## What to do`): `rayshade check --explain CODE`
//! prints it and `docs/diagnostics.md` is generated from it. An example
//! fenced as ```` ```ray ```` is checked by a test: `rayshade check` on it
//! must report the code; the words after `ray` (or `obj`) give another
//! command line, with `IN` standing for the example's file.
//!
//! `RS0xx` are the front end's (lexer, preprocessor, parser, lowering);
//! `RS1xx` and up belong to the linter's rules, except `RS9xx`: export and
//! conversion (`rayshade convert`, `docs/export.md`). A code never changes meaning;
//! `docs/diagnostics.md` is generated from this table (a test keeps it in
//! sync).

use super::Severity;

/// A diagnostic code: stable number, kebab-case name, default severity and a
/// one-line summary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Code {
    pub code: &'static str,
    pub name: &'static str,
    pub severity: Severity,
    pub summary: &'static str,
}

macro_rules! codes {
    ($( $(#[doc = $doc:literal])* $ident:ident = $code:literal, $name:literal, $sev:ident, $summary:literal; )*) => {
        $( $(#[doc = $doc])* pub const $ident: Code = Code { code: $code, name: $name, severity: Severity::$sev, summary: $summary }; )*
        /// Every front-end code, in numeric order.
        pub const ALL: &[Code] = &[$($ident),*];

        /// The doc comment of a code's constant, as written (every line
        /// keeps the space after `///`): the source of its page, which
        /// [`super::docs::page`] renders for `--explain` and
        /// `docs/diagnostics.md`.
        pub fn doc_source(code: &str) -> Option<&'static str> {
            match code {
                $( $code => Some(concat!($($doc, "\n",)* "")), )*
                _ => None,
            }
        }
    };
}

codes! {
    // ---- input and lexing: RS001-RS009
    /// ## What it means
    /// A `/*` comment runs to the end of the file without its `*/`. Comments do
    /// not nest: the first `*/` closes the comment. The original rayshade hangs
    /// forever at the end of such a file.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0   /* the ball
    /// sphere 2 3 0 0
    /// ```
    ///
    /// ## What to do
    /// Close the comment with `*/` where it was meant to end. See
    /// docs/language.md#comments.
    UNTERMINATED_COMMENT = "RS001", "unterminated-comment", Error,
        "a `/*` comment is never closed (the original rayshade hangs on this)";
    /// ## What it means
    /// A character that no rayshade token contains: `{`, `;`, `=`, `"`, `@`, a
    /// `#` in the middle of a line, a control character. rayshade has no quoted
    /// strings and no statement separators.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0;
    /// ```
    ///
    /// ## What to do
    /// Remove the character. Items are separated by white space only; file names
    /// are written without quotes (`heightfield mount.hf`). See
    /// docs/language.md#punctuation.
    INVALID_CHARACTER = "RS002", "invalid-character",  Error,
        "a character that is not part of the rayshade language";
    /// ## What it means
    /// A number token with a second decimal point or a stray exponent: the
    /// reference lexer reads the longest number it can and starts a new one
    /// after it, so `1.5.3` is the two numbers `1.5` and `.3`. That silently
    /// shifts every argument after it.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 1.5.3 0
    /// ```
    ///
    /// ## What to do
    /// Put spaces between numbers, and write each number with at most one
    /// decimal point. See docs/language.md#numbers.
    MALFORMED_NUMBER = "RS003", "malformed-number", Warning,
        "a number that the reference lexer splits into several tokens";
    /// ## What it means
    /// A number too large for a double-precision value (more than about
    /// 1.8 × 10³⁰⁸); the reference would read it as infinity.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1e999 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Write a finite value. See docs/language.md#numbers.
    NUMBER_OUT_OF_RANGE = "RS004", "number-out-of-range", Error,
        "a number too large to be represented";
    /// ## What it means
    /// A `//` comment in a file read without the C preprocessor (`-u`). `//` is
    /// not a comment to rayshade itself; it only works because cpp strips it.
    ///
    /// ## Example
    /// ```ray check -u
    /// sphere 1 0 0 0  // the ball
    /// ```
    ///
    /// ## What to do
    /// Write `/* … */` comments, or read the file with the preprocessor (leave
    /// out `-u`). See docs/language.md#comments and rule RS501.
    CPP_ONLY_COMMENT = "RS005", "cpp-only-comment", Error,
        "a `//` comment without the C preprocessor";
    /// ## What it means
    /// The file has carriage returns (Windows CR LF line ends). The original
    /// rayshade without cpp rejects a carriage return as a syntax error; with
    /// cpp it depends on the preprocessor. This toolchain accepts them.
    ///
    /// ## Example
    /// ```text
    /// sphere 1 0 0 0␍␊
    /// ```
    ///
    /// ## What to do
    /// Nothing, for this toolchain. For the original program, convert the file
    /// to LF line ends (`dos2unix scene.ray`). See docs/language.md#characters.
    CR_LINE_ENDS = "RS006", "cr-line-ends", Info,
        "carriage returns in the input (the original rayshade rejects them without cpp)";
    /// ## What it means
    /// The file contains NUL bytes or other binary data: it is not a scene (an
    /// image, a height field or a compressed file given by mistake).
    ///
    /// ## Example
    /// ```sh
    /// rayshade check mountain.hf
    /// ```
    ///
    /// ## What to do
    /// Name the `.ray` scene file; data files are named inside the scene
    /// (`heightfield mountain.hf`).
    BINARY_INPUT = "RS007", "binary-input", Error,
        "the file is not text";
    /// ## What it means
    /// The file is not valid UTF-8. It is read as Latin-1 so that every byte
    /// stays one character; positions in messages count those characters.
    ///
    /// ## Example
    /// ```text
    /// /* Caf\xe9 scene */ sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Nothing is wrong for rayshade, which only looks at ASCII. To silence it,
    /// convert the file: `iconv -f latin1 -t utf-8 scene.ray`.
    NOT_UTF8 = "RS008", "not-utf8", Warning,
        "the file is not valid UTF-8 and was read as Latin-1";
    /// ## What it means
    /// A line starting with `#` (such as `#define` or `#include`) while
    /// preprocessing is off (`-u`). The reference stops with "unknown '#'
    /// control". Line markers (`# 12 "file"`, `#line 12`) are still accepted.
    ///
    /// ## Example
    /// ```ray check -u
    /// #define R 2
    /// sphere R 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Read the file with the preprocessor (leave out `-u`), or remove the
    /// directive. See docs/language.md#line-markers.
    DIRECTIVE_WITHOUT_CPP = "RS009", "directive-without-cpp", Error,
        "a `#` line other than a line marker while preprocessing is off (`-u`)";

    // ---- syntax: RS010-RS019
    /// ## What it means
    /// The parser expected one kind of token (a number, a name, a keyword, a
    /// parenthesis) and found another. The message says what was expected.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0, 1
    /// ```
    ///
    /// ## What to do
    /// Compare the item with its syntax in docs/language.md (the keyword index
    /// at docs/language.md#keyword-index lists every keyword's section) and
    /// write the missing or misplaced part.
    UNEXPECTED_TOKEN = "RS010", "unexpected-token", Error,
        "the parser expected something else here";
    /// ## What it means
    /// A word where an item keyword (or a texture or light kind) was expected.
    /// Keywords are lower case and spelled exactly; `spheres` or `Sphere` is a
    /// name, not a keyword. Suggestions are offered for near misses.
    ///
    /// ## Example
    /// ```ray
    /// spehre 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Correct the spelling; note that it is `sample`, not `samples`, and `rtod`,
    /// not `rotd`. See docs/language.md#keyword-index.
    UNKNOWN_KEYWORD = "RS011", "unknown-keyword", Error,
        "a word where a keyword was expected";
    /// ## What it means
    /// A keyword is followed by fewer numbers or names than it takes: the next
    /// item's keyword (or the end of the file) came first.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0
    /// ```
    ///
    /// ## What to do
    /// Write every argument (`sphere radius x y z`). The arguments of each
    /// keyword are listed in docs/language.md (see docs/language.md#keyword-index).
    MISSING_ARGUMENTS = "RS012", "missing-arguments", Error,
        "a keyword is missing some of its numbers or names";
    /// ## What it means
    /// A `list`, `grid`, `union`, `intersect` or `difference` is not closed by
    /// `end` before the end of the file. The error points at the aggregate that
    /// was left open.
    ///
    /// ## Example
    /// ```ray
    /// list
    ///     sphere 1 0 0 0
    ///     sphere 1 2 0 0
    /// ```
    ///
    /// ## What to do
    /// Write `end` after the last member. See docs/language.md#aggregates.
    UNCLOSED_AGGREGATE = "RS013", "unclosed-aggregate", Error,
        "a `list`, `grid` or CSG object without its `end`";
    /// ## What it means
    /// An `end` that closes nothing: every aggregate is already closed.
    ///
    /// ## Example
    /// ```ray
    /// list
    ///     sphere 1 0 0 0
    /// end
    /// end
    /// ```
    ///
    /// ## What to do
    /// Remove the extra `end`, or add the `list` it was meant to close. See
    /// docs/language.md#aggregates.
    UNMATCHED_END = "RS014", "unmatched-end", Error,
        "an `end` with no open aggregate";
    /// ## What it means
    /// A `(` without its `)`, or a `)` without its `(`, in an expression.
    ///
    /// ## Example
    /// ```ray
    /// sphere (1 + 2 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Balance the parentheses. An expression is one parenthesised group, such
    /// as `(2 * r)`. See docs/language.md#expressions.
    UNBALANCED_PARENTHESES = "RS015", "unbalanced-parentheses", Error,
        "a `(` without its `)` or the other way round";
    /// ## What it means
    /// An item that may only appear at the top level of the file was written
    /// inside an aggregate: lights, viewing and image options, `define`,
    /// `print` and `atmosphere`. Inside `list`, `grid` and CSG only objects,
    /// `surface`, `applysurf` and `name` are allowed.
    ///
    /// ## Example
    /// ```ray
    /// list
    ///     light 1 point 0 0 5
    ///     sphere 1 0 0 0
    /// end
    /// ```
    ///
    /// ## What to do
    /// Move the item out of the aggregate, to the top level. See
    /// docs/language.md#top-level.
    NOT_ALLOWED_HERE = "RS016", "not-allowed-here", Error,
        "an item that is not allowed inside an aggregate";
    /// ## What it means
    /// A reserved word is used where a name is expected: a surface, object or
    /// variable cannot be called `wood`, `scale` or `light`.
    ///
    /// ## Example
    /// ```ray
    /// surface wood diffuse 0.6 0.4 0.2
    /// sphere wood 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Choose another name (`woodgrain`). The reserved words are listed at
    /// docs/language.md#keywords.
    KEYWORD_AS_NAME = "RS017", "keyword-as-name", Error,
        "a reserved word used as a name";
    /// ## What it means
    /// Inside parentheses, `a/b` without spaces is one file-name token (a path),
    /// not a division, so the expression cannot be read.
    ///
    /// ## Example
    /// ```ray
    /// define w 4
    /// define h 2
    /// sphere (w/h) 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Put spaces around `/`: `(w / h)`. `(w/2)` is fine because a path's last
    /// part cannot start with a digit. See docs/language.md#file-names.
    PATH_IN_EXPRESSION = "RS018", "path-in-expression", Error,
        "`a/b` inside an expression lexes as one file name";
    /// ## What it means
    /// More errors were found in one file than the error limit keeps (100 by
    /// default); the rest are counted and this diagnostic says how many were not
    /// shown. When only warnings and notes were dropped it is an info.
    ///
    /// ## Example
    /// ```sh
    /// rayshade check generated.ray   # a file with thousands of errors
    /// ```
    ///
    /// ## What to do
    /// Fix the first errors (later ones are often consequences), or raise the
    /// limit with `--max-errors N`, which every subcommand that reads scenes
    /// takes.
    TOO_MANY_ERRORS = "RS019", "too-many-errors", Error,
        "the error limit was reached; later errors are not shown";

    // ---- names and semantics: RS020-RS039
    /// ## What it means
    /// A surface name that has not been defined before this point. Surfaces must
    /// be defined with `surface NAME …` before they are used; a bare word after a
    /// primitive keyword is read as a surface name, so `sphere r 0 0 0` looks for
    /// a surface `r`.
    ///
    /// ## Example
    /// ```ray
    /// sphere red 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Define the surface first (`surface red diffuse 1 0 0`), correct the
    /// spelling, or, for a variable, write it in parentheses: `sphere (r) 0 0 0`.
    /// See docs/language.md#surfaces and docs/language.md#number-positions.
    UNDEFINED_SURFACE = "RS020", "undefined-surface", Error,
        "a surface name that is not defined (yet)";
    /// ## What it means
    /// An `object NAME` whose name has not been defined with `name` before this
    /// point.
    ///
    /// ## Example
    /// ```ray
    /// object wheel translate 1 0 0
    /// ```
    ///
    /// ## What to do
    /// Define it first: `name wheel torus 1 0.2 0 0 0 0 0 1`, then instance it
    /// with `object wheel`. See docs/language.md#named-objects.
    UNDEFINED_OBJECT = "RS021", "undefined-object", Error,
        "an `object` whose name is not defined (yet)";
    /// ## What it means
    /// A variable or function in an expression that is not defined (yet).
    /// Variables are defined with `define`; the predefined names are `pi`,
    /// `dtor`, `rtod`, `time`, `frame` and the functions `sin cos tan asin acos
    /// atan sqrt hypot linear`.
    ///
    /// ## Example
    /// ```ray
    /// sphere (radius) 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Define it before use (`define radius 1`) or correct the spelling. See
    /// docs/language.md#define and docs/language.md#predefined-names.
    UNDEFINED_VARIABLE = "RS022", "undefined-variable", Error,
        "a variable or function that is not defined (yet)";
    /// ## What it means
    /// `define` of a name that already exists as a variable, or of a predefined
    /// name (`pi`, `time`, `sin` …). The reference stops with "symbol
    /// redefined".
    ///
    /// ## Example
    /// ```ray
    /// define r 1
    /// define r 2
    /// sphere (r) 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Use a new name for the second value. Variables cannot be changed once
    /// defined. See docs/language.md#define.
    VARIABLE_REDEFINED = "RS023", "variable-redefined", Error,
        "`define` of a name that already exists";
    /// ## What it means
    /// A surface name is defined a second time. It is allowed: later uses get
    /// the new definition, earlier ones keep the old. The reference warns
    /// "Redefinition of surface". (`rayshade lint` reports it as info, since
    /// generated scenes redefine on purpose.)
    ///
    /// ## Example
    /// ```ray
    /// surface red diffuse 1 0 0
    /// surface red diffuse 0.8 0 0
    /// sphere red 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Rename one of them if both are meant; otherwise remove the first. See
    /// docs/language.md#surfaces.
    SURFACE_REDEFINED = "RS024", "surface-redefined", Warning,
        "a surface name defined again (later uses get the new one)";
    /// ## What it means
    /// An expression that depends on `time`, `frame` or `linear` where a
    /// constant number is required. Only the arguments of `translate`, `scale`,
    /// `rotate` and `transform` (and `define`) may vary with time; the camera,
    /// lights, surfaces and primitive sizes are fixed. The reference stops with
    /// "illegal expression use".
    ///
    /// ## Example
    /// ```ray
    /// sphere (1 + time) 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Animate the object with a transform instead, e.g. `sphere 1 0 0 0 scale
    /// (1 + time) (1 + time) (1 + time)`. See docs/language.md#animation.
    TIME_IN_CONSTANT = "RS025", "time-in-constant", Error,
        "a value that depends on `time`, `frame` or `linear` where a constant is required";
    /// ## What it means
    /// A variable called as a function (`r(2)`) or a function used as a value
    /// (`sin` without arguments).
    ///
    /// ## Example
    /// ```ray
    /// define r 2
    /// sphere (r(1)) 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Write variables without parentheses after them and call functions with
    /// their arguments: `(r)`, `(sin(pi / 4))`. See
    /// docs/language.md#predefined-names.
    WRONG_SYMBOL_KIND = "RS026", "wrong-symbol-kind", Error,
        "a variable called as a function or a function used as a variable";
    /// ## What it means
    /// A function called with the wrong number of arguments. The reference does
    /// not check this and silently uses only the arguments it needs; the result
    /// is rarely what was meant.
    ///
    /// ## Example
    /// ```ray
    /// sphere (sin(1, 2)) 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Pass the number the function takes: one for `sin cos tan asin acos atan
    /// sqrt`, two for `hypot`, four for `linear`. See
    /// docs/language.md#predefined-names.
    WRONG_ARGUMENT_COUNT = "RS027", "wrong-argument-count", Error,
        "a function called with the wrong number of arguments";
    /// ## What it means
    /// A `union`, `intersect` or `difference` with other than exactly two
    /// objects. The reference warns and then crashes. Surface definitions,
    /// `applysurf` and `name` inside it do not count.
    ///
    /// ## Example
    /// ```ray
    /// union
    ///     sphere 1 0 0 0
    ///     sphere 1 1 0 0
    ///     sphere 1 2 0 0
    /// end
    /// ```
    ///
    /// ## What to do
    /// Nest the operations: `union union A B end C end`. See
    /// docs/language.md#csg.
    CSG_OPERAND_COUNT = "RS028", "csg-operand-count", Error,
        "a CSG object without exactly two operands (the original rayshade crashes)";
    /// ## What it means
    /// A `list`, `grid` or CSG object with no objects in it (or with only
    /// members that were dropped as degenerate). The reference reports "null
    /// object" and then crashes.
    ///
    /// ## Example
    /// ```ray
    /// list
    /// end
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Put objects in it or remove it. See docs/language.md#aggregates.
    EMPTY_AGGREGATE = "RS029", "empty-aggregate", Error,
        "an aggregate with no objects (the original rayshade crashes)";
    /// ## What it means
    /// The scene has no objects to render: nothing at the top level (objects
    /// only defined with `name`, never instanced with `object`, do not count).
    /// The reference stops.
    ///
    /// ## Example
    /// ```ray
    /// light 1 point 0 0 5
    /// name ball sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Add an object, or instance the named one: `object ball`. See
    /// docs/language.md#named-objects.
    NOTHING_TO_RENDER = "RS030", "nothing-to-render", Warning,
        "the scene has no objects";
    /// ## What it means
    /// Objects nested more than 32 levels deep (every `list`, `grid`, CSG
    /// object and `object` instance on the path counts). The original renderer
    /// does not support deeper nesting.
    ///
    /// ## Example
    /// ```text
    /// name a list sphere 1 0 0 0 end
    /// name b list object a end
    /// …                          (32 levels of names)
    /// ```
    ///
    /// ## What to do
    /// Flatten the hierarchy: a `list` inside a `list` is rarely needed. See
    /// docs/language.md#aggregates.
    NESTING_TOO_DEEP = "RS031", "nesting-too-deep", Error,
        "objects nested deeper than the renderer supports";
    /// ## What it means
    /// An expression that evaluates to NaN or infinity (`0 / 0`, `sqrt(-1)`,
    /// `1 / 0`), a `%` by zero, or a number too large for an integer where an
    /// integer is read. The original program would carry the value into the
    /// scene or crash.
    ///
    /// ## Example
    /// ```ray
    /// sphere (1 / 0) 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Check the expression's operands. See docs/language.md#expressions.
    INVALID_VALUE = "RS032", "invalid-value", Error,
        "an expression that evaluates to NaN or infinity, or divides by zero";
    /// ## What it means
    /// The value written by a `print` item, shown as the reference prints it
    /// (C's `%f`). `print` is a debugging aid with no effect on the scene.
    ///
    /// ## Example
    /// ```ray
    /// define r (2 * pi)
    /// print (r)
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Nothing; remove the `print` when it is no longer needed. See
    /// docs/language.md#print.
    PRINT = "RS033", "print", Info,
        "the value written by a `print` item";
    /// ## What it means
    /// A fractional number where the reference reads an integer (resolution,
    /// sample count, grid size, octaves, frames, light samples, window, the
    /// `atmosphere` index): it is truncated toward zero.
    ///
    /// ## Example
    /// ```ray
    /// screen 320.5 240
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Write the integer you mean. Note that `atmosphere 1.33` is read as index 1
    /// (a reference bug). See docs/language.md#number-positions.
    INTEGER_TRUNCATED = "RS034", "integer-truncated", Warning,
        "a fractional number where the reference reads an integer";

    // ---- geometry, transforms and values: RS040-RS059
    /// ## What it means
    /// A primitive the reference drops because it is degenerate: a sphere,
    /// cylinder, disc or torus radius below 10⁻⁵ (or negative), a box with a zero
    /// extent, a plane or disc with a zero normal, a blob with a tiny metaball,
    /// a polygon with repeated vertices. It is not rendered.
    ///
    /// ## Example
    /// ```ray
    /// sphere 0 0 0 0
    /// sphere 1 3 0 0
    /// ```
    ///
    /// ## What to do
    /// Give the primitive a real size, or remove it. See
    /// docs/language.md#degenerate-primitives.
    DEGENERATE_PRIMITIVE = "RS040", "degenerate-primitive", Warning,
        "a primitive the reference drops because it is degenerate";
    /// ## What it means
    /// A flat triangle whose three points lie on one line: it has no area and
    /// the reference drops it with an advisory.
    ///
    /// ## Example
    /// ```ray
    /// triangle 0 0 0  1 0 0  2 0 0
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Correct the points or remove the triangle (mesh exporters often write
    /// such slivers; they are harmless). See docs/language.md#primitives.
    DEGENERATE_TRIANGLE = "RS041", "degenerate-triangle", Info,
        "a flat triangle with collinear vertices (dropped)";
    /// ## What it means
    /// A Phong triangle (points with vertex normals) whose first vertex normal
    /// points against the triangle's winding `(p2 − p1) × (p3 − p2)`. The
    /// reference reverses the triangle's geometric normal to match.
    ///
    /// ## Example
    /// ```ray
    /// triangle 0 0 0  0 0 -1   1 0 0  0 0 -1   0 1 0  0 0 -1
    /// ```
    ///
    /// ## What to do
    /// Usually nothing. If the mesh came from an exporter, check its winding
    /// order or normal direction. See docs/language.md#primitives.
    REVERSED_PHONG_NORMAL = "RS042", "reversed-phong-normal", Info,
        "a Phong triangle whose vertex normals point against its winding";
    /// ## What it means
    /// An operand of `union`, `intersect` or `difference` is an open surface
    /// (cylinder, cone, disc, plane, triangle, polygon, height field) that does
    /// not by itself enclose a volume. CSG needs solids; the result is only
    /// right if the open pieces together bound a volume with outward normals.
    ///
    /// ## Example
    /// ```ray
    /// difference
    ///     sphere 1 0 0 0
    ///     cylinder 0.5 0 0 -2 0 0 2
    /// end
    /// ```
    ///
    /// ## What to do
    /// Close the operand (a `list` of the cylinder and two `disc` caps facing
    /// out), or use a closed primitive. `rayshade lint` checks this in depth
    /// (RS101). See docs/language.md#csg.
    OPEN_CSG_OPERAND = "RS043", "open-csg-operand", Info,
        "an operand of CSG that does not enclose a volume";
    /// ## What it means
    /// A `scale` with a zero component (|s| < 10⁻⁵): the object would be
    /// flattened to nothing and the transform cannot be inverted. The reference
    /// stops.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0 scale 1 1 0
    /// ```
    ///
    /// ## What to do
    /// Use a small non-zero value (`scale 1 1 0.01`) to flatten an object. See
    /// docs/language.md#transforms.
    ZERO_SCALE = "RS044", "zero-scale", Error,
        "a `scale` with a zero component";
    /// ## What it means
    /// A `transform` whose 3 × 3 matrix cannot be inverted: the three axis
    /// images are not independent. The reference stops.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0 transform 1 0 0  2 0 0  0 0 1
    /// ```
    ///
    /// ## What to do
    /// Check the nine numbers: they are the images of the x, y and z axes, in
    /// that order (row-vector convention). See docs/language.md#transforms.
    SINGULAR_TRANSFORM = "RS045", "singular-transform", Error,
        "a `transform` whose matrix cannot be inverted";
    /// ## What it means
    /// A `rotate` about the zero vector. The reference only warns and uses the
    /// axis as it is, which is not a rotation.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0 rotate 0 0 0 45
    /// ```
    ///
    /// ## What to do
    /// Give the axis (`rotate 0 0 1 45` turns about z). See
    /// docs/language.md#transforms.
    ZERO_ROTATION_AXIS = "RS046", "zero-rotation-axis", Warning,
        "a `rotate` about a zero axis";
    /// ## What it means
    /// A viewing or image option with a value the reference rejects: a sample
    /// count outside 1 to 8, an image size below 1, a window outside the screen,
    /// a grid size below 1, a report frequency below 1.
    ///
    /// ## Example
    /// ```ray
    /// sample 9
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Use a value in the range the message gives. See docs/language.md#options.
    INVALID_OPTION = "RS047", "invalid-option", Error,
        "a viewing or image option with a value the reference rejects";
    /// ## What it means
    /// A light the reference rejects: a directional light with a zero
    /// direction, a spot light aimed at its own position or whose inner angle
    /// exceeds its outer angle, an area light with fewer than one sample along
    /// an edge.
    ///
    /// ## Example
    /// ```ray
    /// light 1 directional 0 0 0
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Give the direction or fix the angles and samples. See
    /// docs/language.md#lights.
    INVALID_LIGHT = "RS048", "invalid-light", Error,
        "a light the reference rejects";
    /// ## What it means
    /// A surface the reference rejects: a transparent surface (`transp` > 0)
    /// with an index of refraction that is not positive.
    ///
    /// ## Example
    /// ```ray
    /// surface glass transp 0.9 index 0
    /// sphere glass 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Give a positive `index` (glass is about 1.5, water 1.33). See
    /// docs/language.md#surface-components.
    INVALID_SURFACE = "RS049", "invalid-surface", Error,
        "a surface the reference rejects";
    /// ## What it means
    /// The `up` vector points along the view direction (from `eyep` to
    /// `lookp`), so the camera cannot tell which way is up. The default up is
    /// `0 0 1`, so looking straight down or up needs another `up`. The
    /// reference stops.
    ///
    /// ## Example
    /// ```ray
    /// eyep 0 0 10
    /// lookp 0 0 0
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Give an `up` that is not parallel to the view, e.g. `up 0 1 0` when
    /// looking along z. See docs/language.md#viewing.
    VIEW_UP_PARALLEL = "RS050", "view-up-parallel", Error,
        "the `up` vector is parallel to the view direction";
    /// ## What it means
    /// `eyep` and `lookp` are the same point: there is no view direction.
    ///
    /// ## Example
    /// ```ray
    /// eyep 0 0 0
    /// lookp 0 0 0
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Move the eye or the look point. The defaults are `eyep 0 -10 0` and
    /// `lookp 0 0 0`. See docs/language.md#viewing.
    EYE_AT_LOOK = "RS051", "eye-at-look", Error,
        "`eyep` and `lookp` are the same point";
    /// ## What it means
    /// Transforms written after `eyep` are parsed by the reference and then
    /// ignored: the camera cannot be transformed.
    ///
    /// ## Example
    /// ```ray
    /// eyep 0 -10 0 rotate 0 0 1 45
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Compute the eye position yourself and write it, and remove the
    /// transforms. See docs/language.md#viewing.
    EYEP_TRANSFORMS_IGNORED = "RS052", "eyep-transforms-ignored", Warning,
        "transforms written after `eyep` (the reference ignores them)";
    /// ## What it means
    /// A second `outfile`: only the first one in a file counts (and none counts
    /// when the command line names the output with `-O`).
    ///
    /// ## Example
    /// ```ray
    /// outfile a.mtv
    /// outfile b.mtv
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Keep one `outfile`. See docs/language.md#outfile.
    OUTFILE_IGNORED = "RS053", "outfile-ignored", Warning,
        "a second `outfile` (only the first counts)";
    /// ## What it means
    /// A mapping the reference rejects: degenerate mapping vectors (a zero or
    /// parallel `axis` and `uaxis`, or `vaxis` and `uaxis` for `map planar`).
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0 texture image world.mtv map cylindrical 0 0 0 0 0 1 0 0 1
    /// ```
    ///
    /// ## What to do
    /// Give two axes that are non-zero and not parallel. See
    /// docs/language.md#mappings.
    INVALID_TEXTURE = "RS054", "invalid-texture", Error,
        "a texture or mapping the reference rejects";
    /// ## What it means
    /// An `atmosphere` the reference rejects: an index of refraction that is
    /// not positive. The index is read as an integer (a reference bug), so
    /// `atmosphere 0.5` is index 0.
    ///
    /// ## Example
    /// ```ray
    /// atmosphere 0 fog 1 1 1 10 10 10
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Give a positive integer index, or leave it out (the default is 1). See
    /// docs/language.md#atmosphere.
    INVALID_ATMOSPHERE = "RS055", "invalid-atmosphere", Error,
        "an atmosphere the reference rejects";
    /// ## What it means
    /// An option given again where only its first occurrence counts: `window`
    /// and the file name of `report`. (Most options keep their last value.)
    ///
    /// ## Example
    /// ```ray
    /// window 0 99 0 99
    /// window 0 49 0 49
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Keep the one you mean. See docs/language.md#options.
    FIRST_WINS = "RS056", "first-wins", Warning,
        "an option given again where only the first occurrence counts";

    // ---- data files: RS060-RS069
    /// ## What it means
    /// An image, height field or colormap file named in the scene cannot be
    /// read. The reference opens these relative to the current working
    /// directory (not the scene's folder); this toolchain looks there first and
    /// then beside the scene. `check` and `lint` warn; `render` stops, as
    /// the reference does, and so does `convert` for a height field or a
    /// colormap, since the export would be wrong. Image textures are not
    /// exported and `verify` leaves textures out, so for a missing image
    /// `convert` and `verify` warn and go on without the texture.
    ///
    /// ## Example
    /// ```ray
    /// heightfield nothere.hf
    /// ```
    ///
    /// ## What to do
    /// Check the name, and run from the folder the scene expects (or copy the
    /// file there). A name from a macro (the examples' `IMAGEFILE`) is given
    /// with `--define NAME=PATH`. See docs/language.md#file-names.
    DATA_FILE_MISSING = "RS060", "data-file-missing", Warning,
        "an image, height field or colormap file that cannot be read";
    /// ## What it means
    /// A data file with the wrong contents: a height field whose size does not
    /// match its sample count, a colormap line without three numbers, an image
    /// that is not a readable mtv, PNG or RLE file, a three-channel image where
    /// a component needs one channel.
    ///
    /// ## Example
    /// ```text
    /// heightfield broken.hf      (a file of 7 bytes)
    /// ```
    ///
    /// ## What to do
    /// Regenerate the file. The formats are described at
    /// docs/language.md#heightfield and docs/language.md#colormaps.
    DATA_FILE_INVALID = "RS061", "data-file-invalid", Warning,
        "an image, height field or colormap file with the wrong contents";

    // ---- preprocessor: RS070-RS089
    /// ## What it means
    /// An `#include` file that cannot be found: neither beside the including
    /// file nor in an `-I` directory. The surfaces, objects and variables
    /// the file would have defined are then not reported as undefined
    /// (RS020-RS022) anywhere in the unit: one error for the one cause, with
    /// a note that counts the names left unreported.
    ///
    /// ## Example
    /// ```ray
    /// #include "colors.def"
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Check the name, or add the folder that holds it with `-I DIR`. See
    /// docs/language.md#preprocessor.
    INCLUDE_NOT_FOUND = "RS070", "include-not-found", Error,
        "an `#include` file that cannot be found";
    /// ## What it means
    /// A file includes itself, directly or through other files. Without include
    /// guards this would never end.
    ///
    /// ## Example
    /// ```text
    /// a.ray:  #include "b.ray"
    /// b.ray:  #include "a.ray"
    /// ```
    ///
    /// ## What to do
    /// Remove the cycle, or guard the file: `#ifndef A_RAY` / `#define A_RAY` /
    /// … / `#endif`. See docs/language.md#preprocessor.
    INCLUDE_CYCLE = "RS071", "include-cycle", Error,
        "a file that includes itself, directly or through others";
    /// ## What it means
    /// `#include` nested more than 200 levels deep (or more than the total
    /// number of includes one scene may have): almost certainly a file
    /// including itself through others under guards that never close.
    ///
    /// ## Example
    /// ```text
    /// a.ray includes b.ray includes c.ray … 200 levels
    /// ```
    ///
    /// ## What to do
    /// Flatten the includes. See docs/language.md#preprocessor.
    INCLUDE_TOO_DEEP = "RS072", "include-too-deep", Error,
        "`#include` nested too deeply";
    /// ## What it means
    /// Macro expansion grew beyond the limit (a macro that expands to several
    /// copies of another grows exponentially); the expansion was stopped.
    ///
    /// ## Example
    /// ```text
    /// #define A x x x x x x x x x x
    /// #define B A A A A A A A A A A
    /// #define C B B B B B B B B B B    … and so on
    /// ```
    ///
    /// ## What to do
    /// Rewrite the macros; generate such scenes with a script instead. See
    /// docs/language.md#preprocessor.
    MACRO_EXPANSION_LIMIT = "RS073", "macro-expansion-limit", Error,
        "a macro expansion that grows beyond the limit";
    /// ## What it means
    /// An `#if`, `#ifdef` or `#ifndef` without its `#endif` before the end of
    /// the file.
    ///
    /// ## Example
    /// ```ray
    /// #ifndef R
    /// #define R 1
    /// sphere R 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Add the `#endif`. See docs/language.md#preprocessor.
    UNTERMINATED_CONDITIONAL = "RS074", "unterminated-conditional", Error,
        "an `#if`, `#ifdef` or `#ifndef` without `#endif`";
    /// ## What it means
    /// An `#else`, `#elif` or `#endif` with no open `#if`.
    ///
    /// ## Example
    /// ```ray
    /// sphere 1 0 0 0
    /// #endif
    /// ```
    ///
    /// ## What to do
    /// Remove it or add the `#if` it belongs to. See
    /// docs/language.md#preprocessor.
    UNMATCHED_CONDITIONAL = "RS075", "unmatched-conditional", Error,
        "an `#else`, `#elif` or `#endif` without `#if`";
    /// ## What it means
    /// A `#` at the start of a line followed by something that is not a
    /// directive (`#inlcude`), or a directive written wrongly (`#include`
    /// without a file name, `#define` without a name).
    ///
    /// ## Example
    /// ```ray
    /// #inlcude "colors.def"
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Correct the directive. The preprocessor understands `#include`,
    /// `#define`, `#undef`, `#if`, `#ifdef`, `#ifndef`, `#elif`, `#else`,
    /// `#endif`, `#error`, `#warning` and line markers. See
    /// docs/language.md#preprocessor.
    INVALID_DIRECTIVE = "RS076", "invalid-directive", Error,
        "an unknown or malformed `#` directive";
    /// ## What it means
    /// A function-like macro called with the wrong number of arguments, or whose
    /// argument list is not closed.
    ///
    /// ## Example
    /// ```ray
    /// #define EXPAND(x) scale x x x
    /// sphere 1 0 0 0 EXPAND(1, 2)
    /// ```
    ///
    /// ## What to do
    /// Pass the arguments the macro's definition names. See
    /// docs/language.md#preprocessor.
    MACRO_ARGUMENTS = "RS077", "macro-arguments", Error,
        "a function-like macro called with the wrong arguments";
    /// ## What it means
    /// An `#if` or `#elif` expression that cannot be evaluated (a syntax error,
    /// a missing expression). The condition counts as false.
    ///
    /// ## Example
    /// ```ray
    /// #if 1 +
    /// sphere 1 0 0 0
    /// #endif
    /// ```
    ///
    /// ## What to do
    /// Write an integer constant expression; `defined(NAME)` tests a macro. See
    /// docs/language.md#preprocessor.
    INVALID_CONDITION = "RS078", "invalid-condition", Error,
        "an `#if` expression that cannot be evaluated";
    /// ## What it means
    /// An `#error` directive was reached: the scene's author marked this
    /// combination of macros as unsupported.
    ///
    /// ## Example
    /// ```ray
    /// #ifndef SIZE
    /// #error define SIZE with --define SIZE=N
    /// #endif
    /// ```
    ///
    /// ## What to do
    /// Do what the message asks, usually defining a macro on the command line
    /// (`--define SIZE=4` or `-P -DSIZE=4`).
    ERROR_DIRECTIVE = "RS079", "error-directive", Error,
        "an `#error` directive";
    /// ## What it means
    /// A macro defined again with a different body; later uses get the new
    /// body.
    ///
    /// ## Example
    /// ```ray
    /// #define R 1
    /// #define R 2
    /// sphere R 0 0 0
    /// ```
    ///
    /// ## What to do
    /// `#undef` it first if the change is meant, or rename one of them. See
    /// docs/language.md#preprocessor.
    MACRO_REDEFINED = "RS080", "macro-redefined", Warning,
        "a macro defined again with a different body";
    /// ## What it means
    /// A `#warning` directive was reached.
    ///
    /// ## Example
    /// ```ray
    /// #warning this scene is slow to render
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Read the message; it comes from the scene's author.
    WARNING_DIRECTIVE = "RS081", "warning-directive", Warning,
        "a `#warning` directive";
    /// ## What it means
    /// A `--define`, `--undefine` or `-P` argument that cannot be used: a value
    /// that is not a macro name (an error), or a cpp option the built-in
    /// preprocessor does not know (a warning; it is ignored).
    ///
    /// ## Example
    /// ```sh
    /// rayshade check --define 9=1 scene.ray
    /// rayshade render -P "-C -DSIZE=2" scene.ray
    /// ```
    ///
    /// ## What to do
    /// Write `--define NAME` or `--define NAME=VALUE`; `-P` understands
    /// `-DNAME[=VALUE]`, `-UNAME` and `-IDIR`.
    INVALID_MACRO_OPTION = "RS082", "invalid-macro-option", Error,
        "a `--define`, `--undefine` or `-P` argument that cannot be used";

    // ---- I/O: RS090-RS099
    /// ## What it means
    /// A file or folder that cannot be read or written: it does not exist, its
    /// permissions forbid it, or the disk failed.
    ///
    /// ## Example
    /// ```sh
    /// rayshade check nothere.ray
    /// ```
    ///
    /// ## What to do
    /// Check the path (relative paths are relative to the current directory)
    /// and the file's permissions.
    IO_ERROR = "RS090", "io-error", Error,
        "a file that cannot be read";
    /// ## What it means
    /// A `rayshade.toml` (or `--config` file) that `lint` cannot use: TOML
    /// syntax, a table or key it does not know (with a did-you-mean), or a
    /// value of the wrong kind or an unknown rule code. It is reported once,
    /// at its file:line:col, and the run stops with exit status 2.
    ///
    /// ## Example
    /// ```toml
    /// [lnt]
    /// select = ["RS1"]
    /// ```
    ///
    /// ## What to do
    /// Correct the table or key the message points at (`[lint]` here); the
    /// settings are listed in docs/lint.md, "Configuration".
    INVALID_CONFIG = "RS091", "invalid-config", Error,
        "a `rayshade.toml` that cannot be used: TOML syntax, an unknown table or key, a bad value";
    /// ## What it means
    /// `render --tile I/N` cannot render band I alone with the reference's
    /// random stream. The reference draws its random numbers from one stream in
    /// pixel order, and with adaptive supersampling (`sample` 2 to 8) or with
    /// something that draws while tracing (`gloss`, an area light, an extended
    /// light that casts shadows) how many numbers a row takes depends on the
    /// image above it: a band's first number is known only once every row
    /// above it has been rendered. See docs/distributed.md, "The random
    /// stream".
    ///
    /// ## Example
    /// ```sh
    /// rayshade render -S 3 --tile 2/4 -O t2.png scene.ray
    /// ```
    ///
    /// ## What to do
    /// Add `--fast`: each tile renders only its rows, with `--fast`'s stream
    /// (the same sampling, other noise), and the assembled image is the one
    /// `rayshade render --fast` gives. Or add `--exact`: each tile is the
    /// reference's, but renders every row above it too (no time saved). Or
    /// render with `-S 1` and no drawing textures or lights, where tiles are
    /// exact and independent.
    TILE_STREAM_NOT_SPLIT = "RS093", "tile-stream-not-split", Error,
        "`render --tile` on a scene whose exact random stream cannot be split into bands";
    /// ## What it means
    /// A file given to `rayshade assemble` is not a tile: not a PNG, a PNG
    /// without the `rayshade-tile` description that `render --tile` writes
    /// (a whole image, or a tile whose metadata a tool stripped), or a tile
    /// whose pixels do not fit its description.
    ///
    /// ## Example
    /// ```sh
    /// rayshade assemble image.png t2.png -O out.png
    /// ```
    ///
    /// ## What to do
    /// Pass the PNG files written by `rayshade render … --tile I/N -O FILE.png`,
    /// unchanged.
    NOT_A_TILE = "RS094", "not-a-tile", Error,
        "a file given to `assemble` that is not a tile written by `render --tile`";
    /// ## What it means
    /// Two tiles given to `rayshade assemble` belong to different images: another
    /// scene (or included file), other options, another number of bands,
    /// another frame, another random stream or another rayshade version. The
    /// message names the first thing that differs and shows both values.
    ///
    /// ## Example
    /// ```sh
    /// rayshade assemble t1.png other-scene-t2.png -O out.png
    /// ```
    ///
    /// ## What to do
    /// Render every tile of an image from the same scene files with the same
    /// options, only `--tile`'s I changing; assemble one frame at a time.
    TILE_MISMATCH = "RS095", "tile-mismatch", Error,
        "tiles given to `assemble` that belong to different images";
    /// ## What it means
    /// Two files given to `rayshade assemble` hold the same band of the image.
    ///
    /// ## Example
    /// ```sh
    /// rayshade assemble t1.png t1-copy.png t2.png -O out.png
    /// ```
    ///
    /// ## What to do
    /// Pass each band once.
    TILE_OVERLAP = "RS096", "tile-overlap", Error,
        "two tiles given to `assemble` hold the same band";
    /// ## What it means
    /// The tiles given to `rayshade assemble` do not cover the image: a band of
    /// the N is missing (its job failed, or its file was not passed).
    ///
    /// ## Example
    /// ```sh
    /// rayshade assemble t1.png t2.png t4.png -O out.png
    /// ```
    ///
    /// ## What to do
    /// Render the missing bands with `rayshade render … --tile I/N` and the
    /// same options as the others, and pass every tile.
    TILE_MISSING = "RS097", "tile-missing", Error,
        "the tiles given to `assemble` miss a band of the image";
    /// ## What it means
    /// A bug in rayshade that it caught and recovered from: a helper thread
    /// panicked (today only the thread that reads the second half of a very
    /// large file ahead of the parser). The work it would have done was done
    /// again on the main thread, so the result is complete; the message
    /// says what panicked.
    ///
    /// ## Example
    /// ```text
    /// warning[RS099]: internal error: the read-ahead of the second half panicked: …
    /// ```
    ///
    /// ## What to do
    /// Nothing is wrong with the scene. Please report the bug with the file
    /// and the message.
    INTERNAL_ERROR = "RS099", "internal-error", Warning,
        "a bug in rayshade that it recovered from (a helper thread panicked); the result is complete";

    // ---- export and conversion (`rayshade convert`): RS900-RS949
    /// ## What it means
    /// `rayshade convert` cannot convert this pair of files: an extension it
    /// does not know, NFF as the output (NFF is read only), or an option that
    /// does not apply (`--embed` without `.gltf` output, an invalid
    /// tolerance).
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert scene.ray scene.stl
    /// ```
    ///
    /// ## What to do
    /// Write to `.glb`, `.gltf`, `.obj` or `.ray`; read `.ray`, `.obj`, `.gltf`,
    /// `.glb` or `.nff`. See docs/export.md and docs/import.md.
    UNSUPPORTED_CONVERSION = "RS900", "unsupported-conversion", Error,
        "a pair of input and output formats that `rayshade convert` cannot handle (yet)";
    /// ## What it means
    /// An infinite `plane` cannot be a mesh: it is exported as a square around
    /// the scene, large enough to look infinite from the camera.
    ///
    /// ## Example
    /// ```ray convert IN out.obj
    /// plane 0 0 0  0 0 1
    /// sphere 1 0 0 1
    /// ```
    ///
    /// ## What to do
    /// Nothing, usually. To control the size, replace the plane in the scene
    /// with a large `box` or `poly`. See docs/export.md.
    PLANE_CUT = "RS901", "plane-cut", Info,
        "an infinite plane exported as a finite square around the scene";
    /// ## What it means
    /// One object would need more triangles at the requested tolerance than
    /// `--max-triangles` allows (one million by default); it is left out of the
    /// export.
    ///
    /// ## Example
    /// ```ray convert IN out.obj --max-triangles 10
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Loosen the tolerance (`--tolerance 1%`, `--angle 30`) or raise the cap
    /// (`--max-triangles 5000000`). See docs/export.md.
    TOO_MANY_TRIANGLES = "RS902", "too-many-triangles", Error,
        "an object whose tessellation would exceed the triangle cap (`--max-triangles`)";
    /// ## What it means
    /// An operand of a CSG object is not a closed, outward-facing solid (it is
    /// open, inside out or self-intersecting, or the program was built without
    /// the Manifold library), so the boolean cannot be evaluated on meshes; the
    /// two operands are exported as they are.
    ///
    /// ## Example
    /// ```ray convert IN out.obj
    /// difference
    ///     sphere 1 0 0 0
    ///     disc 2 0 0 0 0 0 1
    /// end
    /// ```
    ///
    /// ## What to do
    /// Make each operand a closed solid (close cylinders with discs facing out;
    /// see RS101 and RS105 of `rayshade lint`). See docs/language.md#csg.
    CSG_OPERAND_REJECTED = "RS903", "csg-operand-rejected", Warning,
        "a CSG operand that is not a closed, outward solid; the operands are exported as they are";
    /// ## What it means
    /// The edges of a polygon cross each other. rayshade fills such a polygon by
    /// the non-zero winding rule, and so does the export, but the shape is
    /// rarely what was meant.
    ///
    /// ## Example
    /// ```ray convert IN out.obj
    /// poly 0 1 0  -0.588 -0.809 0  0.951 0.309 0  -0.951 0.309 0  0.588 -0.809 0
    /// ```
    ///
    /// ## What to do
    /// Order the vertices around the outline. See docs/language.md#primitives.
    SELF_INTERSECTING_POLYGON = "RS904", "self-intersecting-polygon", Warning,
        "a polygon whose edges cross (exported filled by the non-zero winding rule)";
    /// ## What it means
    /// A height field cannot be exported: its file is missing or invalid.
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert terrain.ray terrain.glb    # terrain.hf is missing
    /// ```
    ///
    /// ## What to do
    /// Make the height field's file readable from the current directory. See
    /// docs/language.md#heightfield.
    HEIGHTFIELD_EXPORT = "RS905", "heightfield-export", Error,
        "a height field that cannot be exported (file missing or invalid)";
    /// ## What it means
    /// A procedural texture has no equivalent in the output format and is
    /// left out: the surface's own colours are used. Colour textures are
    /// baked into images by default (checker, blotch, marble, fbm and wood
    /// can be); the others (`stripe`, `cloud`, `sky`, `windy`, `mount`,
    /// colormaps), and every texture with `--no-bake`, are dropped.
    ///
    /// ## Example
    /// ```ray convert IN out.obj --no-bake
    /// sphere 1 0 0 0 texture wood
    /// ```
    ///
    /// ## What to do
    /// Leave baking on (`--bake-textures N` sets the images' size) for the
    /// textures that can be baked. See docs/export.md.
    TEXTURE_DROPPED = "RS906", "texture-dropped", Warning,
        "a procedural texture that is not carried over to the export";
    /// ## What it means
    /// A light is exported as an approximation: glTF has no extended or area
    /// lights, no spot falloff like rayshade's and no `noshadow`, and
    /// rayshade's lights do not fall off with distance while glTF's point
    /// and spot lights do (their intensity gives what the camera sees the
    /// light rayshade gives it on average; when far surfaces would need a
    /// base colour above 1 they are raised, and the message says by how
    /// much).
    ///
    /// ## Example
    /// ```ray convert IN out.glb
    /// light 1 point 0 0 5
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Nothing; adjust the lights in the viewer if needed. See docs/export.md.
    LIGHT_APPROXIMATED = "RS907", "light-approximated", Info,
        "a light exported as an approximation (extended, area, spot falloff, no distance falloff, noshadow)";
    /// ## What it means
    /// The scene has animated transforms (using `time`, `frame` or `linear`);
    /// the export holds one moment, the scene's `starttime` or `--time T`.
    ///
    /// ## Example
    /// ```ray convert IN out.obj
    /// sphere 1 0 0 0 translate (linear(0, 0, 1, 2)) 0 0
    /// ```
    ///
    /// ## What to do
    /// Pick the moment with `--time T`. See docs/language.md#animation.
    ANIMATION_FROZEN = "RS908", "animation-frozen", Info,
        "animated transforms exported at the start time";
    /// ## What it means
    /// A feature of the scene that the output format cannot express (fog and
    /// other atmospheric effects, rayshade's ambient term, which glTF gets as
    /// the scene's `environment` in extras, depth of field, missing height
    /// field samples); it is kept in the file's extras where the format has
    /// them, or left out.
    ///
    /// ## Example
    /// ```ray convert IN out.glb
    /// atmosphere fog 0.5 0.5 0.5  10 10 10
    /// sphere 1 0 0 0
    /// ```
    ///
    /// ## What to do
    /// Nothing; the export is as close as the format allows. See docs/export.md.
    NOT_CARRIED_OVER = "RS909", "not-carried-over", Info,
        "a scene feature the output format cannot express";
    /// ## What it means
    /// A primitive gives no triangles: a polygon with no area, a blob whose
    /// metaballs never reach the threshold. Nothing is exported for it (and
    /// rayshade renders nothing for it either).
    ///
    /// ## Example
    /// ```ray convert IN out.obj
    /// blob 2  1 1 0 0 0
    /// sphere 1 3 0 0
    /// ```
    ///
    /// ## What to do
    /// Remove the primitive or correct its numbers. See
    /// docs/language.md#primitives.
    NOTHING_EXPORTED = "RS910", "nothing-exported", Info,
        "a primitive that gives no triangles (degenerate polygon, blob below its threshold)";
    /// ## What it means
    /// A CSG operand is a `list` or `grid` of pieces that overlap. rayshade's
    /// CSG treats the list as a collection of separate surfaces, so where the
    /// other operand reaches the overlap (and a `difference` does not remove
    /// it whole) it shows the pieces' internal surfaces inside the result;
    /// the export uses their union, so the two differ there. Whether the
    /// overlap shows is decided by the analysis behind lint's RS102, so
    /// `convert` and `lint` agree; for pieces it does not model (only
    /// spheres, boxes and capped cylinders are), the warning says the
    /// overlap was measured and that whether it shows is not decided.
    ///
    /// ## Example
    /// ```ray convert IN out.obj
    /// difference
    ///     list
    ///         sphere 1 0 0 0
    ///         sphere 1 1 0 0
    ///     end
    ///     box -3 -3 0  3 3 3
    /// end
    /// ```
    ///
    /// ## What to do
    /// Use `union` instead of `list` for overlapping solids inside CSG. See
    /// docs/language.md#csg and rule RS102.
    OVERLAPPING_OPERAND_PIECES = "RS911", "overlapping-operand-pieces", Warning,
        "a `list` operand of a `difference` or `intersect` whose pieces overlap where the other operand reaches (rayshade shows their internal surfaces there; lint's RS102)";
    /// ## What it means
    /// Instancing (`object` of named objects that themselves instance others)
    /// expands to more nodes than the export allows; the rest is left out.
    ///
    /// ## Example
    /// ```text
    /// name a list sphere 1 0 0 0 sphere 1 2 0 0 end
    /// name b list object a object a translate 4 0 0 end
    /// …  each level doubles the count
    /// ```
    ///
    /// ## What to do
    /// Export a smaller part of the scene, or reduce the nesting. See
    /// docs/export.md.
    EXPORT_TOO_LARGE = "RS912", "export-too-large", Error,
        "instancing expands to more nodes than the export allows";
    /// ## What it means
    /// The evaluated CSG result has a piece of almost no thickness: the two
    /// operands have coincident surfaces. rayshade renders such places
    /// speckled. This is the library's deep CSG analysis
    /// (`rayshade::csg::deep`); `rayshade lint --deep` reports the same
    /// finding as its rule RS106.
    ///
    /// ## Example
    /// ```text
    /// difference
    ///     box 0 0 0  2 2 2
    ///     box 1 0 0  3 2 2
    /// end
    /// ```
    ///
    /// ## What to do
    /// Move one operand so that its faces do not lie on the other's (make the
    /// subtracted box a little larger). See docs/language.md#csg and rule RS103.
    CSG_SLIVER = "RS913", "csg-sliver", Warning,
        "a CSG result with a near-zero-thickness piece (coincident surfaces)";
    /// ## What it means
    /// A disc that caps a cylinder or cone inside a CSG operand has its normal
    /// pointing into the solid. rayshade decides inside and outside from that
    /// normal; the export turns the cap to face out.
    ///
    /// ## Example
    /// ```ray convert IN out.obj
    /// difference
    ///     list
    ///         cylinder 1 0 0 0 0 0 1
    ///         disc 1 0 0 0 0 0 1
    ///         disc 1 0 0 1 0 0 1
    ///     end
    ///     sphere 0.5 0 0 1
    /// end
    /// ```
    ///
    /// ## What to do
    /// Point every cap's normal away from the solid (the bottom cap's normal is
    /// `0 0 -1` here). See docs/language.md#csg-rules.
    DISC_CAP_REVERSED = "RS914", "disc-cap-reversed", Info,
        "a disc capping a cylinder or cone in a CSG operand faces inward";
    /// A polygon's edges cross or overlap in a way its triangulation could
    /// not resolve exactly: more crossings or pairs of edges than the limits
    /// allow (`MAX_POLYGON_CROSSINGS`, `MAX_POLYGON_EDGE_PAIRS`, see Limits
    /// below), or edges meeting so nearly at one point that cutting them on
    /// the grid of the triangulation (about 1e-12 of the polygon's size)
    /// keeps making new crossings. Its triangles were then cut by ear
    /// clipping, which ignores the crossings: they cover about the polygon's
    /// area, not exactly what rayshade fills by the non-zero winding rule.
    /// Both conversion (a `poly`, a face of a mesh) and import (an OBJ or NFF
    /// face) say it.
    ///
    /// ## Example
    /// ```text
    /// poly  0 0 0  1 1e-13 0  2 0 0  3 1e-13 0 …   hundreds of edges along
    ///                                               one line, crossing
    /// ```
    ///
    /// ## What to do
    /// Split the polygon into simple ones (edges that do not cross), or
    /// order its vertices around its outline. See docs/export.md.
    POLYGON_APPROXIMATED = "RS915", "polygon-approximated", Warning,
        "a polygon too tangled to triangulate exactly; its triangles only approximate it";
    /// ## What it means
    /// A 3D printer needs closed solids, so STL and 3MF hold only the closed,
    /// outward-facing parts of the scene. This surface bounds no volume (a
    /// plane, a lone triangle or polygon, a cylinder or cone without caps that
    /// meet it, a height field) or its faces point inward, and it is left out
    /// of the file; the solids are written.
    ///
    /// ## Example
    /// ```ray convert IN out.stl
    /// plane 0 0 0  0 0 1
    /// sphere 1 0 0 1
    /// ```
    ///
    /// ## What to do
    /// Nothing, if the surface is scenery (a floor). To print it, make it a
    /// solid: a `box` instead of a plane, a cylinder closed by two `disc` caps
    /// that face out. See docs/export.md#stl-and-3mf.
    OPEN_SURFACE_LEFT_OUT = "RS916", "open-surface-left-out", Warning,
        "an open surface left out of an STL or 3MF file";
    /// ## What it means
    /// The scene has no closed solid to print: everything in it is an open
    /// surface (RS916), so an STL or 3MF file would be empty. Nothing is
    /// written.
    ///
    /// ## Example
    /// ```ray convert IN out.3mf
    /// plane 0 0 0  0 0 1
    /// ```
    ///
    /// ## What to do
    /// Give the scene a solid (sphere, box, torus, a closed mesh, CSG of
    /// them), or convert to .glb or .obj, which keep open surfaces. See
    /// docs/export.md#stl-and-3mf.
    NO_SOLID = "RS917", "no-solid", Error,
        "a scene with no closed solid converted to STL or 3MF";
    /// ## What it means
    /// OBJ has no instancing, so every use of a shared mesh (a named object
    /// instanced many times, the one unit sphere of thousands of spheres) is
    /// written out in full; here that made the file large. The message gives
    /// the size, and the size with each mesh written once.
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert spd/balls.ray balls.obj   # 7,381 spheres: 2.02 GB
    /// ```
    ///
    /// ## What to do
    /// Convert to `.glb`, which keeps each shared mesh once, or loosen
    /// `--tolerance`. See docs/export.md.
    INSTANCING_EXPANDED = "RS920", "instancing-expanded", Warning,
        "an OBJ export made large by writing out every instance of shared meshes";
    /// ## What it means
    /// glTF's PBR material cannot hold this rayshade surface exactly, and
    /// the message says what the mapping changed: a mirror whose colour
    /// differs in hue from the diffuse colour (one metallic factor mixes
    /// them), diffuse plus mirror or transmission above 1 (clamped), a
    /// highlight broader than any PBR lobe, a sharp mirror whose highlight
    /// becomes a point (glTF has one roughness), a faint mirror blurred into
    /// the highlight, an index of refraction below 1 or of 1 with a mirror,
    /// an extinct that is no attenuation, colours outside 0–1,
    /// translucency, `noshadow`, or a diffuse colour fitted to rayshade's
    /// shading where ambient and diffuse differ. The surface's own values
    /// are kept in the material's `extras.rayshade`.
    ///
    /// ## Example
    /// ```text
    /// surface red diffuse .8 0 0 specular .5 .5 .5 reflect 1   # a white mirror on red
    /// ```
    ///
    /// ## What to do
    /// Nothing, if the look is close enough; docs/export.md ("Materials")
    /// has the mapping table and what each line approximates.
    MATERIAL_APPROXIMATED = "RS921", "material-approximated", Info,
        "a surface that glTF's PBR material approximates, with what changed";

    // ---- import (`rayshade convert` from OBJ, glTF, NFF): RS950-RS969
    /// ## What it means
    /// A line of a mesh file that cannot be read: a value that is not a
    /// number, missing values, an unknown statement. That element is left out.
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// v 0 0 0
    /// v 1 x 0
    /// v 0 1 0
    /// f 1 2 3
    /// ```
    ///
    /// ## What to do
    /// Correct the line in the mesh file (or in the program that wrote it). See
    /// docs/import.md.
    MESH_SYNTAX = "RS950", "mesh-syntax", Warning,
        "a line of a mesh file that cannot be read (not a number, missing values, unknown statement); that element is left out";
    /// ## What it means
    /// A face refers to a vertex, normal or texture coordinate that does not
    /// exist (or could not be read); the face is left out.
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// v 0 0 0
    /// v 1 0 0
    /// v 0 1 0
    /// f 1 2 9
    /// ```
    ///
    /// ## What to do
    /// Correct the index. OBJ indices start at 1; negative ones count back from
    /// the last element. See docs/import.md.
    MESH_INDEX = "RS951", "mesh-index-out-of-range", Warning,
        "a face that refers to a vertex, normal or texture coordinate that does not exist or could not be read; the face is left out";
    /// ## What it means
    /// A face with fewer than three distinct vertices, or no area; it is left
    /// out (rayshade would drop it too).
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// v 0 0 0
    /// v 1 0 0
    /// v 0 1 0
    /// f 1 2 3
    /// f 1 1 2
    /// ```
    ///
    /// ## What to do
    /// Nothing, usually; exporters write such faces. See docs/import.md.
    DEGENERATE_FACE = "RS952", "degenerate-face", Warning,
        "a face with fewer than three vertices or no area; it is left out";
    /// ## What it means
    /// A material library (`mtllib`) cannot be read; the faces using its
    /// materials get rayshade's default surface.
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// mtllib nothere.mtl
    /// v 0 0 0
    /// v 1 0 0
    /// v 0 1 0
    /// f 1 2 3
    /// ```
    ///
    /// ## What to do
    /// Put the `.mtl` file beside the OBJ file (names are relative to it). See
    /// docs/import.md.
    MISSING_MATERIAL_LIBRARY = "RS953", "missing-material-library", Warning,
        "a material library (`mtllib`) that cannot be read; its materials get the default surface";
    /// ## What it means
    /// A `usemtl` names a material no library defines; its faces get the
    /// default surface.
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// v 0 0 0
    /// v 1 0 0
    /// v 0 1 0
    /// usemtl steel
    /// f 1 2 3
    /// ```
    ///
    /// ## What to do
    /// Define the material in the `.mtl` file, or correct the name. See
    /// docs/import.md.
    UNDEFINED_MATERIAL = "RS954", "undefined-material", Warning,
        "a material name that no library defines; its faces get the default surface";
    /// ## What it means
    /// A material names a texture image file that does not exist; the material
    /// is imported without it.
    ///
    /// ## Example
    /// ```text
    /// steel.mtl:  newmtl steel
    ///             map_Kd scratches.png     (no such file)
    /// ```
    ///
    /// ## What to do
    /// Put the image where the material library says (relative to the `.mtl`
    /// file). See docs/import.md.
    MISSING_TEXTURE = "RS955", "missing-texture", Warning,
        "a texture file a material names that does not exist";
    /// ## What it means
    /// Something in the mesh file that rayshade cannot express is left out:
    /// lines, points, curves, emission, texture maps other than colour.
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// v 0 0 0
    /// v 1 0 0
    /// v 0 1 0
    /// l 1 2
    /// f 1 2 3
    /// ```
    ///
    /// ## What to do
    /// Nothing; the rest of the mesh is imported. See docs/import.md.
    MESH_ELEMENT_DROPPED = "RS956", "mesh-element-dropped", Info,
        "something in a mesh file rayshade cannot express (lines, points, curves, emission, texture maps); it is left out";
    /// ## What it means
    /// The mesh file cannot be read at all: not glTF, a truncated binary, a
    /// buffer it refers to is missing.
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert broken.glb scene.ray
    /// ```
    ///
    /// ## What to do
    /// Export the file again, and keep its `.bin` and images beside a `.gltf`.
    /// See docs/import.md.
    INVALID_MESH_FILE = "RS957", "invalid-mesh-file", Error,
        "a mesh file that cannot be read at all (not glTF, a missing buffer)";
    /// ## What it means
    /// Polygons with more than three corners are written as triangles, because
    /// rayshade's `poly` is flat and carries no vertex normals or texture
    /// coordinates. Said once per mesh, with the count.
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// v 0 0 0
    /// v 1 0 0
    /// v 1 1 0.5
    /// v 0 1 0
    /// f 1 2 3 4
    /// ```
    ///
    /// ## What to do
    /// Nothing; the triangles show the same surface. See docs/import.md.
    MESH_TRIANGULATED = "RS958", "mesh-triangulated", Info,
        "polygons written as triangles (non-planar, with normals or uvs, or in a smoothing group); said once per mesh with the count";
    /// ## What it means
    /// A PNG texture is written as an mtv image for the original rayshade, which
    /// keeps neither an alpha channel nor 16-bit samples.
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert model.gltf model.ray     # model's textures are PNG
    /// ```
    ///
    /// ## What to do
    /// Nothing, for the original program. Keep the PNGs with `--texture-format
    /// png` when rendering with this toolchain only. See docs/import.md.
    TEXTURE_CONVERTED = "RS960", "texture-converted", Info,
        "a PNG texture written as an mtv image for the original rayshade, which keeps neither its alpha channel nor 16-bit samples";
    /// ## What it means
    /// The file was written by `rayshade convert`, and the export could not
    /// put this part of the original scene into it, so reading it back
    /// cannot restore it: a procedural texture that was dropped (or baked
    /// into an image, which comes back as an `image` texture), a CSG object
    /// the export left unevaluated (both operands come back), the camera,
    /// lights, background and render settings of an OBJ file (OBJ has no
    /// place for them).
    ///
    /// ## Example
    /// ```obj convert IN out.ray
    /// # rayshade 0.1.0 convert: 1 triangles, instances expanded
    /// # rayshade up: z (the scene's +Z is this file's +Z)
    /// v 0 0 0
    /// v 1 0 0
    /// v 0 1 0
    /// f 1 2 3
    /// ```
    ///
    /// ## What to do
    /// Convert the original `.ray` scene rather than the export when you
    /// need it whole; `.glb` keeps more of it than `.obj` (docs/import.md,
    /// "Round trips").
    NOT_READ_BACK = "RS961", "not-read-back", Info,
        "a part of the original scene that a file written by `rayshade convert` does not hold, so it is not read back";
    /// ## What it means
    /// The `rayshade` values a file written by `rayshade convert` carries
    /// (glTF `extras.rayshade`, the `# rayshade` comments of OBJ and MTL
    /// files) are not used here: a value has the wrong form, the file was
    /// written with a newer extras schema, or the element was changed
    /// after the export (a camera or light moved in another program) so
    /// that the exact values no longer describe it. The standard value of
    /// the format is read instead.
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert scene.ray scene.gltf
    /// # edit scene.gltf: the camera's "extras": {"rayshade": {"fov": "wide", …}}
    /// rayshade convert scene.gltf back.ray   # RS962 at cameras[0].extras.rayshade.fov
    /// ```
    ///
    /// ## What to do
    /// Nothing, if the element was edited on purpose. Otherwise re-export
    /// from the `.ray` scene (docs/export.md, "Extras").
    NATIVE_VALUES_IGNORED = "RS962", "native-values-ignored", Warning,
        "rayshade's own values in a file it wrote that cannot be used (malformed, a newer schema, or edited since); the format's standard value is read instead";

    // ---- the `.ray` writer and `rayshade fmt`: RS970-RS979
    /// ## What it means
    /// A value that the rayshade language cannot express (infinite or NaN)
    /// reached the `.ray` writer; it is written as 0.
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert broken.gltf scene.ray    # a NaN coordinate in the file
    /// ```
    ///
    /// ## What to do
    /// Check where the value came from (usually the input mesh file). See
    /// docs/format.md.
    UNWRITABLE_VALUE = "RS970", "unwritable-value", Error,
        "a value the rayshade language cannot express (infinite or NaN); written as 0";
    /// ## What it means
    /// A name (of a material, mesh or node) that is not a rayshade identifier or
    /// is a keyword; it is renamed in the written file.
    ///
    /// ## Example
    /// ```text
    /// usemtl wood       (in an OBJ file: `wood` is a rayshade keyword)
    /// ```
    ///
    /// ## What to do
    /// Nothing; the renamed name is used consistently. Rename it in the source
    /// file to keep it. See docs/language.md#words.
    NAME_RENAMED = "RS971", "name-renamed", Warning,
        "a name that is not a rayshade identifier (or is a keyword), renamed in the written file";
    /// ## What it means
    /// A file name (an image or height field) that cannot be written as one
    /// rayshade word or path: it has spaces, quotes, or a part that starts with
    /// a digit.
    ///
    /// ## Example
    /// ```text
    /// map_Kd my texture.png
    /// ```
    ///
    /// ## What to do
    /// Rename the file: rayshade file names are words or paths whose parts start
    /// with a letter. See docs/language.md#file-names.
    UNWRITABLE_FILE_NAME = "RS972", "unwritable-file-name", Error,
        "a file name that cannot be written as one rayshade word or path";
    /// ## What it means
    /// A surface binding or value that the `.ray` syntax cannot state exactly;
    /// the nearest form is written (for example a copy of an anonymous surface
    /// becomes a new surface).
    ///
    /// ## Example
    /// ```sh
    /// rayshade convert scene.ray copy.ray
    /// ```
    ///
    /// ## What to do
    /// Compare the written scene with the original where it matters. See
    /// docs/format.md.
    BINDING_APPROXIMATED = "RS973", "binding-approximated", Warning,
        "a surface binding or value the `.ray` syntax cannot state exactly; the nearest form is written";
    /// ## What it means
    /// Degenerate objects that the reference drops (RS040, RS041) are not
    /// written to the `.ray` output.
    ///
    /// ## Example
    /// ```ray convert IN out.ray
    /// sphere 0 0 0 0
    /// sphere 1 3 0 0
    /// ```
    ///
    /// ## What to do
    /// Nothing; the written scene renders the same. See docs/format.md.
    DROPPED_NOT_WRITTEN = "RS974", "dropped-not-written", Info,
        "degenerate objects the reference drops are not written by the model writer";
    /// ## What it means
    /// `rayshade fmt --expand` needs a scene that reads without errors; this
    /// file has errors, so it is left as it is.
    ///
    /// ## Example
    /// ```ray fmt --expand IN
    /// sphere 1 0 0
    /// ```
    ///
    /// ## What to do
    /// Fix the errors shown (`rayshade check FILE`) and run it again. See
    /// docs/format.md.
    FMT_UNPARSABLE = "RS975", "fmt-unparsable", Error,
        "a file `rayshade fmt` leaves alone because it does not parse (with `--expand`: because the scene has errors)";
}

/// Looks a code up by number (`RS012`) or name (`missing-arguments`).
pub fn find(key: &str) -> Option<Code> {
    ALL.iter()
        .copied()
        .find(|c| c.code.eq_ignore_ascii_case(key) || c.name == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_unique_and_ordered() {
        for pair in ALL.windows(2) {
            assert!(
                pair[0].code < pair[1].code,
                "{} before {}",
                pair[0].code,
                pair[1].code
            );
        }
        let mut names: Vec<_> = ALL.iter().map(|c| c.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ALL.len());
    }
}
