//! The table of front-end diagnostic codes.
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
    ($( $(#[$doc:meta])* $ident:ident = $code:literal, $name:literal, $sev:ident, $summary:literal; )*) => {
        $( $(#[$doc])* pub const $ident: Code = Code { code: $code, name: $name, severity: Severity::$sev, summary: $summary }; )*
        /// Every front-end code, in numeric order.
        pub const ALL: &[Code] = &[$($ident),*];
    };
}

codes! {
    // ---- input and lexing: RS001-RS009
    UNTERMINATED_COMMENT = "RS001", "unterminated-comment", Error,
        "a `/*` comment is never closed (the original rayshade hangs on this)";
    INVALID_CHARACTER = "RS002", "invalid-character",  Error,
        "a character that is not part of the rayshade language";
    MALFORMED_NUMBER = "RS003", "malformed-number", Warning,
        "a number that the reference lexer splits into several tokens";
    NUMBER_OUT_OF_RANGE = "RS004", "number-out-of-range", Error,
        "a number too large to be represented";
    CPP_ONLY_COMMENT = "RS005", "cpp-only-comment", Error,
        "a `//` comment without the C preprocessor";
    CR_LINE_ENDS = "RS006", "cr-line-ends", Info,
        "carriage returns in the input (the original rayshade rejects them without cpp)";
    BINARY_INPUT = "RS007", "binary-input", Error,
        "the file is not text";
    NOT_UTF8 = "RS008", "not-utf8", Warning,
        "the file is not valid UTF-8 and was read as Latin-1";
    DIRECTIVE_WITHOUT_CPP = "RS009", "directive-without-cpp", Error,
        "a `#` line other than a line marker while preprocessing is off (`-u`)";

    // ---- syntax: RS010-RS019
    UNEXPECTED_TOKEN = "RS010", "unexpected-token", Error,
        "the parser expected something else here";
    UNKNOWN_KEYWORD = "RS011", "unknown-keyword", Error,
        "a word where a keyword was expected";
    MISSING_ARGUMENTS = "RS012", "missing-arguments", Error,
        "a keyword is missing some of its numbers or names";
    UNCLOSED_AGGREGATE = "RS013", "unclosed-aggregate", Error,
        "a `list`, `grid` or CSG object without its `end`";
    UNMATCHED_END = "RS014", "unmatched-end", Error,
        "an `end` with no open aggregate";
    UNBALANCED_PARENTHESES = "RS015", "unbalanced-parentheses", Error,
        "a `(` without its `)` or the other way round";
    NOT_ALLOWED_HERE = "RS016", "not-allowed-here", Error,
        "an item that is not allowed inside an aggregate";
    KEYWORD_AS_NAME = "RS017", "keyword-as-name", Error,
        "a reserved word used as a name";
    PATH_IN_EXPRESSION = "RS018", "path-in-expression", Error,
        "`a/b` inside an expression lexes as one file name";
    TOO_MANY_ERRORS = "RS019", "too-many-errors", Error,
        "the error limit was reached; later errors are not shown";

    // ---- names and semantics: RS020-RS039
    UNDEFINED_SURFACE = "RS020", "undefined-surface", Error,
        "a surface name that is not defined (yet)";
    UNDEFINED_OBJECT = "RS021", "undefined-object", Error,
        "an `object` whose name is not defined (yet)";
    UNDEFINED_VARIABLE = "RS022", "undefined-variable", Error,
        "a variable or function that is not defined (yet)";
    VARIABLE_REDEFINED = "RS023", "variable-redefined", Error,
        "`define` of a name that already exists";
    SURFACE_REDEFINED = "RS024", "surface-redefined", Warning,
        "a surface name defined again (later uses get the new one)";
    TIME_IN_CONSTANT = "RS025", "time-in-constant", Error,
        "a value that depends on `time`, `frame` or `linear` where a constant is required";
    WRONG_SYMBOL_KIND = "RS026", "wrong-symbol-kind", Error,
        "a variable called as a function or a function used as a variable";
    WRONG_ARGUMENT_COUNT = "RS027", "wrong-argument-count", Error,
        "a function called with the wrong number of arguments";
    CSG_OPERAND_COUNT = "RS028", "csg-operand-count", Error,
        "a CSG object without exactly two operands (the original rayshade crashes)";
    EMPTY_AGGREGATE = "RS029", "empty-aggregate", Error,
        "an aggregate with no objects (the original rayshade crashes)";
    NOTHING_TO_RENDER = "RS030", "nothing-to-render", Warning,
        "the scene has no objects";
    NESTING_TOO_DEEP = "RS031", "nesting-too-deep", Error,
        "objects nested deeper than the renderer supports";
    INVALID_VALUE = "RS032", "invalid-value", Error,
        "an expression that evaluates to NaN or infinity, or divides by zero";
    PRINT = "RS033", "print", Info,
        "the value written by a `print` item";
    INTEGER_TRUNCATED = "RS034", "integer-truncated", Warning,
        "a fractional number where the reference reads an integer";

    // ---- geometry, transforms and values: RS040-RS059
    DEGENERATE_PRIMITIVE = "RS040", "degenerate-primitive", Warning,
        "a primitive the reference drops because it is degenerate";
    DEGENERATE_TRIANGLE = "RS041", "degenerate-triangle", Info,
        "a flat triangle with collinear vertices (dropped)";
    REVERSED_PHONG_NORMAL = "RS042", "reversed-phong-normal", Info,
        "a Phong triangle whose vertex normals point against its winding";
    OPEN_CSG_OPERAND = "RS043", "open-csg-operand", Info,
        "an operand of CSG that does not enclose a volume";
    ZERO_SCALE = "RS044", "zero-scale", Error,
        "a `scale` with a zero component";
    SINGULAR_TRANSFORM = "RS045", "singular-transform", Error,
        "a `transform` whose matrix cannot be inverted";
    ZERO_ROTATION_AXIS = "RS046", "zero-rotation-axis", Warning,
        "a `rotate` about a zero axis";
    INVALID_OPTION = "RS047", "invalid-option", Error,
        "a viewing or image option with a value the reference rejects";
    INVALID_LIGHT = "RS048", "invalid-light", Error,
        "a light the reference rejects";
    INVALID_SURFACE = "RS049", "invalid-surface", Error,
        "a surface the reference rejects";
    VIEW_UP_PARALLEL = "RS050", "view-up-parallel", Error,
        "the `up` vector is parallel to the view direction";
    EYE_AT_LOOK = "RS051", "eye-at-look", Error,
        "`eyep` and `lookp` are the same point";
    EYEP_TRANSFORMS_IGNORED = "RS052", "eyep-transforms-ignored", Warning,
        "transforms written after `eyep` (the reference ignores them)";
    OUTFILE_IGNORED = "RS053", "outfile-ignored", Warning,
        "a second `outfile` (only the first counts)";
    INVALID_TEXTURE = "RS054", "invalid-texture", Error,
        "a texture or mapping the reference rejects";
    INVALID_ATMOSPHERE = "RS055", "invalid-atmosphere", Error,
        "an atmosphere the reference rejects";
    FIRST_WINS = "RS056", "first-wins", Warning,
        "an option given again where only the first occurrence counts";

    // ---- data files: RS060-RS069
    DATA_FILE_MISSING = "RS060", "data-file-missing", Warning,
        "an image, height field or colormap file that cannot be read";
    DATA_FILE_INVALID = "RS061", "data-file-invalid", Warning,
        "an image, height field or colormap file with the wrong contents";

    // ---- preprocessor: RS070-RS089
    INCLUDE_NOT_FOUND = "RS070", "include-not-found", Error,
        "an `#include` file that cannot be found";
    INCLUDE_CYCLE = "RS071", "include-cycle", Error,
        "a file that includes itself, directly or through others";
    INCLUDE_TOO_DEEP = "RS072", "include-too-deep", Error,
        "`#include` nested too deeply";
    MACRO_EXPANSION_LIMIT = "RS073", "macro-expansion-limit", Error,
        "a macro expansion that grows beyond the limit";
    UNTERMINATED_CONDITIONAL = "RS074", "unterminated-conditional", Error,
        "an `#if`, `#ifdef` or `#ifndef` without `#endif`";
    UNMATCHED_CONDITIONAL = "RS075", "unmatched-conditional", Error,
        "an `#else`, `#elif` or `#endif` without `#if`";
    INVALID_DIRECTIVE = "RS076", "invalid-directive", Error,
        "an unknown or malformed `#` directive";
    MACRO_ARGUMENTS = "RS077", "macro-arguments", Error,
        "a function-like macro called with the wrong arguments";
    INVALID_CONDITION = "RS078", "invalid-condition", Error,
        "an `#if` expression that cannot be evaluated";
    ERROR_DIRECTIVE = "RS079", "error-directive", Error,
        "an `#error` directive";
    MACRO_REDEFINED = "RS080", "macro-redefined", Warning,
        "a macro defined again with a different body";
    WARNING_DIRECTIVE = "RS081", "warning-directive", Warning,
        "a `#warning` directive";
    INVALID_MACRO_OPTION = "RS082", "invalid-macro-option", Error,
        "a `--define`, `--undefine` or `-P` argument that cannot be used";

    // ---- I/O: RS090-RS099
    IO_ERROR = "RS090", "io-error", Error,
        "a file that cannot be read";

    // ---- export and conversion (`rayshade convert`): RS900-RS949
    UNSUPPORTED_CONVERSION = "RS900", "unsupported-conversion", Error,
        "a pair of input and output formats that `rayshade convert` cannot handle (yet)";
    PLANE_CUT = "RS901", "plane-cut", Info,
        "an infinite plane exported as a finite square around the scene";
    TOO_MANY_TRIANGLES = "RS902", "too-many-triangles", Error,
        "an object whose tessellation would exceed the triangle cap (`--max-triangles`)";
    CSG_OPERAND_REJECTED = "RS903", "csg-operand-rejected", Warning,
        "a CSG operand that is not a closed, outward solid; the operands are exported as they are";
    SELF_INTERSECTING_POLYGON = "RS904", "self-intersecting-polygon", Warning,
        "a polygon whose edges cross (exported filled by the non-zero winding rule)";
    HEIGHTFIELD_EXPORT = "RS905", "heightfield-export", Error,
        "a height field that cannot be exported (file missing or invalid)";
    TEXTURE_DROPPED = "RS906", "texture-dropped", Warning,
        "a procedural texture that is not carried over to the export";
    LIGHT_APPROXIMATED = "RS907", "light-approximated", Info,
        "a light exported as an approximation (extended, area, spot falloff, no distance falloff)";
    ANIMATION_FROZEN = "RS908", "animation-frozen", Info,
        "animated transforms exported at the start time";
    NOT_CARRIED_OVER = "RS909", "not-carried-over", Info,
        "a scene feature the output format cannot express";
    NOTHING_EXPORTED = "RS910", "nothing-exported", Info,
        "a primitive that gives no triangles (degenerate polygon, blob below its threshold)";
    OVERLAPPING_OPERAND_PIECES = "RS911", "overlapping-operand-pieces", Warning,
        "a CSG operand made of overlapping pieces (rayshade shows their internal surfaces)";
    EXPORT_TOO_LARGE = "RS912", "export-too-large", Error,
        "instancing expands to more nodes than the export allows";
    CSG_SLIVER = "RS913", "csg-sliver", Warning,
        "a CSG result with a near-zero-thickness piece (coincident surfaces)";
    DISC_CAP_REVERSED = "RS914", "disc-cap-reversed", Info,
        "a disc capping a cylinder or cone in a CSG operand faces inward";

    // ---- import (`rayshade convert` from OBJ, glTF, NFF): RS950-RS969
    MESH_SYNTAX = "RS950", "mesh-syntax", Warning,
        "a line of a mesh file that cannot be read (not a number, missing values, unknown statement); that element is left out";
    MESH_INDEX = "RS951", "mesh-index-out-of-range", Warning,
        "a face that refers to a vertex, normal or texture coordinate that does not exist or could not be read; the face is left out";
    DEGENERATE_FACE = "RS952", "degenerate-face", Warning,
        "a face with fewer than three vertices or no area; it is left out";
    MISSING_MATERIAL_LIBRARY = "RS953", "missing-material-library", Warning,
        "a material library (`mtllib`) that cannot be read; its materials get the default surface";
    UNDEFINED_MATERIAL = "RS954", "undefined-material", Warning,
        "a material name that no library defines; its faces get the default surface";
    MISSING_TEXTURE = "RS955", "missing-texture", Warning,
        "a texture file a material names that does not exist";
    MESH_ELEMENT_DROPPED = "RS956", "mesh-element-dropped", Info,
        "something in a mesh file rayshade cannot express (lines, points, curves, emission, texture maps); it is left out";
    INVALID_MESH_FILE = "RS957", "invalid-mesh-file", Error,
        "a mesh file that cannot be read at all (not glTF, a missing buffer)";
    MESH_TRIANGULATED = "RS958", "mesh-triangulated", Info,
        "polygons written as triangles (non-planar, with normals or uvs, or in a smoothing group); said once per mesh with the count";
    TEXTURE_CONVERTED = "RS960", "texture-converted", Info,
        "a PNG texture written as an mtv image for the original rayshade, which keeps neither its alpha channel nor 16-bit samples";

    // ---- the `.ray` writer and `rayshade fmt`: RS970-RS979
    UNWRITABLE_VALUE = "RS970", "unwritable-value", Error,
        "a value the rayshade language cannot express (infinite or NaN); written as 0";
    NAME_RENAMED = "RS971", "name-renamed", Warning,
        "a name that is not a rayshade identifier (or is a keyword), renamed in the written file";
    UNWRITABLE_FILE_NAME = "RS972", "unwritable-file-name", Error,
        "a file name that cannot be written as one rayshade word or path";
    BINDING_APPROXIMATED = "RS973", "binding-approximated", Warning,
        "a surface binding or value the `.ray` syntax cannot state exactly; the nearest form is written";
    DROPPED_NOT_WRITTEN = "RS974", "dropped-not-written", Info,
        "degenerate objects the reference drops are not written by the model writer";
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
