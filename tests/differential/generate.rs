//! Random scenes for the differential tests: valid ones built from the
//! language's pieces (primitives, CSG, named objects, transforms,
//! textures, surfaces, lights, preprocessor directives), and almost-valid
//! ones with one deliberate mistake. Each scene lists the features it
//! uses, so that a disagreement can be tabled by feature.

/// A xorshift64* generator: the same seed gives the same scenes.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03 | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    /// True with probability 1/n.
    pub fn one_in(&mut self, n: usize) -> bool {
        self.below(n) == 0
    }
    /// A number in [lo, hi), with two decimals (exact in text).
    pub fn num(&mut self, lo: f64, hi: f64) -> String {
        let steps = ((hi - lo) * 100.0).max(1.0) as usize;
        let v = lo + self.below(steps) as f64 / 100.0;
        trim(v)
    }
    pub fn pick<'a>(&mut self, list: &[&'a str]) -> &'a str {
        list[self.below(list.len())]
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s
    }
}

/// A generated scene.
pub struct Generated {
    pub text: String,
    /// The features it uses (sorted, unique), for the disagreement tables.
    pub features: Vec<&'static str>,
    /// The mistake made in it, for almost-valid scenes.
    pub mistake: Option<&'static str>,
}

/// What a scene may hold.
#[derive(Clone, Copy)]
pub struct Kinds {
    /// Procedural textures (their noise is the original's, but the
    /// pixel test may leave them out to find other causes).
    pub textures: bool,
    /// Preprocessor directives.
    pub cpp: bool,
}

struct Builder<'r> {
    rng: &'r mut Rng,
    out: String,
    features: Vec<&'static str>,
    surfaces: Vec<String>,
    names: Vec<String>,
    kinds: Kinds,
}

const CLOSED: &[&str] = &["sphere", "box", "torus"];

impl Builder<'_> {
    /// The scene made, its features sorted.
    fn finish(self) -> Generated {
        let mut features = self.features;
        features.sort_unstable();
        Generated {
            text: self.out,
            features,
            mistake: None,
        }
    }

    fn feature(&mut self, f: &'static str) {
        if !self.features.contains(&f) {
            self.features.push(f);
        }
    }

    fn vec3(&mut self, r: f64) -> String {
        format!(
            "{} {} {}",
            self.rng.num(-r, r),
            self.rng.num(-r, r),
            self.rng.num(-r, r)
        )
    }

    fn colour(&mut self) -> String {
        format!(
            "{} {} {}",
            self.rng.num(0.0, 1.0),
            self.rng.num(0.0, 1.0),
            self.rng.num(0.0, 1.0)
        )
    }

    fn surface_def(&mut self, name: &str) -> String {
        let mut s = format!("surface {name}");
        s += &format!(" ambient {}", self.colour());
        s += &format!(" diffuse {}", self.colour());
        if self.rng.one_in(2) {
            self.feature("specular");
            s += &format!(
                " specular {} specpow {}",
                self.colour(),
                self.rng.num(1.0, 60.0)
            );
        }
        if self.rng.one_in(4) {
            self.feature("reflect");
            s += &format!(" reflect {}", self.rng.num(0.0, 1.0));
        }
        if self.rng.one_in(5) {
            self.feature("transparent");
            s += &format!(
                " transp {} index {}",
                self.rng.num(0.0, 1.0),
                self.rng.num(1.0, 2.0)
            );
        }
        if self.rng.one_in(8) {
            self.feature("translucent");
            s += &format!(" translu {} {} 10", self.rng.num(0.0, 1.0), self.colour());
        }
        if self.rng.one_in(10) {
            self.feature("noshadow");
            s += " noshadow";
        }
        s
    }

    /// An optional surface name after a primitive keyword.
    fn surf(&mut self) -> String {
        if !self.surfaces.is_empty() && !self.rng.one_in(3) {
            let i = self.rng.below(self.surfaces.len());
            format!(" {}", self.surfaces[i])
        } else {
            String::new()
        }
    }

    fn primitive(&mut self, closed_only: bool) -> String {
        let kinds: &[&str] = if closed_only {
            CLOSED
        } else {
            &[
                "sphere", "box", "torus", "cylinder", "cone", "disc", "triangle", "poly", "plane",
            ]
        };
        let kind = self.rng.pick(kinds);
        let surf = self.surf();
        let c = self.vec3(2.0);
        let body = match kind {
            "sphere" => {
                self.feature("sphere");
                format!("sphere{surf} {} {c}", self.rng.num(0.3, 1.5))
            }
            "box" => {
                self.feature("box");
                let d = format!(
                    "{} {} {}",
                    self.rng.num(0.2, 1.2),
                    self.rng.num(0.2, 1.2),
                    self.rng.num(0.2, 1.2)
                );
                format!("box{surf} {c} {}", add(&c, &d))
            }
            "torus" => {
                self.feature("torus");
                let axis = self.axis();
                format!(
                    "torus{surf} {} {} {c} {axis}",
                    self.rng.num(0.8, 1.5),
                    self.rng.num(0.1, 0.5)
                )
            }
            "cylinder" => {
                self.feature("cylinder");
                let top = self.vec3(2.0);
                format!("cylinder{surf} {} {c} {top}", self.rng.num(0.1, 0.8))
            }
            "cone" => {
                self.feature("cone");
                let top = self.vec3(2.0);
                format!(
                    "cone{surf} {} {c} {} {top}",
                    self.rng.num(0.1, 0.8),
                    self.rng.num(0.0, 0.5)
                )
            }
            "disc" => {
                self.feature("disc");
                let axis = self.axis();
                format!("disc{surf} {} {c} {axis}", self.rng.num(0.2, 1.5))
            }
            "triangle" => {
                self.feature("triangle");
                format!("triangle{surf} {c} {} {}", self.vec3(2.0), self.vec3(2.0))
            }
            "poly" => {
                self.feature("poly");
                let z = self.rng.num(-1.0, 1.0);
                let (x, y) = (self.rng.num(-2.0, 0.0), self.rng.num(-2.0, 0.0));
                let (w, h) = (self.rng.num(0.5, 2.0), self.rng.num(0.5, 2.0));
                let x2 = trim(parse(&x) + parse(&w));
                let y2 = trim(parse(&y) + parse(&h));
                format!("poly{surf} {x} {y} {z} {x2} {y} {z} {x2} {y2} {z} {x} {y2} {z}")
            }
            _ => {
                self.feature("plane");
                format!("plane{surf} 0 0 {} 0 0 1", self.rng.num(-3.0, -1.0))
            }
        };
        body + &self.modifiers()
    }

    fn axis(&mut self) -> String {
        let a = self
            .rng
            .pick(&["0 0 1", "0 1 0", "1 0 0", "1 1 0", "0.3 0.2 1"]);
        a.to_string()
    }

    /// Transforms and textures after an object.
    fn modifiers(&mut self) -> String {
        let mut s = String::new();
        if self.kinds.textures && self.rng.one_in(4) {
            s += &self.texture();
        }
        for _ in 0..self.rng.below(3) {
            s += &self.transform();
        }
        s
    }

    fn transform(&mut self) -> String {
        self.feature("transform");
        match self.rng.below(4) {
            0 => format!(" translate {}", self.vec3(1.5)),
            1 => format!(" rotate {} {}", self.axis(), self.rng.num(-90.0, 90.0)),
            2 => format!(
                " scale {} {} {}",
                self.rng.num(0.5, 1.5),
                self.rng.num(0.5, 1.5),
                self.rng.num(0.5, 1.5)
            ),
            _ => {
                self.feature("matrix");
                format!(
                    " transform {} 0 0 0 {} 0 0 0 {} {}",
                    self.rng.num(0.5, 1.5),
                    self.rng.num(0.5, 1.5),
                    self.rng.num(0.5, 1.5),
                    self.vec3(0.5)
                )
            }
        }
    }

    fn texture(&mut self) -> String {
        let kind = self.rng.pick(&[
            "checker", "marble", "wood", "bump", "fbm", "blotch", "fbmbump", "gloss",
        ]);
        let t = match kind {
            "checker" | "blotch" if self.surfaces.is_empty() => {
                self.feature("texture wood");
                " texture wood".to_string()
            }
            "checker" => {
                self.feature("texture checker");
                let i = self.rng.below(self.surfaces.len());
                format!(" texture checker {}", self.surfaces[i])
            }
            "blotch" => {
                self.feature("texture blotch");
                let i = self.rng.below(self.surfaces.len());
                format!(
                    " texture blotch {} {}",
                    self.rng.num(0.1, 0.9),
                    self.surfaces[i]
                )
            }
            "marble" => {
                self.feature("texture marble");
                " texture marble".to_string()
            }
            "wood" => {
                self.feature("texture wood");
                " texture wood".to_string()
            }
            "bump" => {
                self.feature("texture bump");
                format!(" texture bump {}", self.rng.num(0.1, 2.0))
            }
            "fbm" => {
                self.feature("texture fbm");
                format!(" texture fbm 0 1 0.5 2 {} 0", 1 + self.rng.below(5))
            }
            "fbmbump" => {
                self.feature("texture fbmbump");
                format!(" texture fbmbump 0 1 0.5 2 {}", 1 + self.rng.below(5))
            }
            _ => {
                self.feature("texture gloss");
                format!(" texture gloss {}", self.rng.num(0.5, 1.0))
            }
        };
        if self.rng.one_in(2) {
            self.feature("texture transform");
            t + &format!(
                " scale {} {} {}",
                self.rng.num(0.2, 2.0),
                self.rng.num(0.2, 2.0),
                self.rng.num(0.2, 2.0)
            )
        } else {
            t
        }
    }

    /// An object: a primitive, a CSG pair, an aggregate or an instance.
    fn object(&mut self, depth: usize) -> String {
        let roll = if depth > 2 { 0 } else { self.rng.below(10) };
        match roll {
            0..=5 => self.primitive(false),
            6 => self.csg(depth),
            7 => {
                self.feature("list");
                let mut s = "list\n".to_string();
                for _ in 0..1 + self.rng.below(3) {
                    s += &format!("  {}\n", self.object(depth + 1));
                }
                s + "end" + &self.modifiers()
            }
            8 => {
                self.feature("grid");
                let n = 1 + self.rng.below(4);
                let mut s = format!("grid {n} {n} {n}\n");
                for _ in 0..1 + self.rng.below(4) {
                    s += &format!("  {}\n", self.primitive(false));
                }
                s + "end"
            }
            _ if !self.names.is_empty() => {
                self.feature("instance");
                let i = self.rng.below(self.names.len());
                let name = self.names[i].clone();
                format!("object {name}{}", self.modifiers())
            }
            _ => self.primitive(false),
        }
    }

    /// A closed solid: a closed primitive or a CSG object of them.
    fn solid(&mut self, depth: usize) -> String {
        if depth < 2 && self.rng.one_in(4) {
            self.csg(depth + 1)
        } else {
            self.primitive(true)
        }
    }

    fn csg(&mut self, depth: usize) -> String {
        let op = self.rng.pick(&["union", "intersect", "difference"]);
        self.feature(match op {
            "union" => "csg union",
            "intersect" => "csg intersect",
            _ => "csg difference",
        });
        let a = self.solid(depth + 1);
        let b = self.solid(depth + 1);
        if a.contains("torus") || b.contains("torus") {
            self.feature("csg with torus");
        }
        // No surface after the keyword: an aggregate takes none (RS011).
        format!("{op} {a} {b} end{}", self.modifiers())
    }
}

fn parse(s: &str) -> f64 {
    s.parse().unwrap_or(0.0)
}

fn add(a: &str, b: &str) -> String {
    a.split(' ')
        .zip(b.split(' '))
        .map(|(x, y)| trim(parse(x) + parse(y)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A valid scene.
pub fn valid(rng: &mut Rng, kinds: Kinds) -> Generated {
    let mut b = Builder {
        rng,
        out: String::new(),
        features: Vec::new(),
        surfaces: Vec::new(),
        names: Vec::new(),
        kinds,
    };
    let mut radius = "0.8".to_string();
    if kinds.cpp && b.rng.one_in(3) {
        b.feature("cpp");
        radius = "R".to_string();
        b.out += &format!(
            "#define R {}\n#define OFFSET(x) ((x) + 0.5)\n",
            b.rng.num(0.3, 1.0)
        );
        if b.rng.one_in(2) {
            b.out += "#if 0\nthis is not rayshade\n#endif\n";
        }
        if b.rng.one_in(2) {
            b.out += "#ifdef R\n/* R is defined */\n#else\nnot reached\n#endif\n";
        }
    }
    b.out += &format!(
        "eyep {} {} {}\n",
        b.rng.num(-3.0, 3.0),
        b.rng.num(-12.0, -7.0),
        b.rng.num(1.0, 5.0)
    );
    let look = b.vec3(0.5);
    b.out += &format!("lookp {look}\n");
    let fov = b.rng.num(35.0, 60.0);
    b.out += &format!("fov {fov}\n");
    if b.rng.one_in(2) {
        b.feature("background");
        let colour = b.colour();
        b.out += &format!("background {colour}\n");
    }
    for _ in 0..1 + b.rng.below(2) {
        let light = match b.rng.below(4) {
            0 => {
                b.feature("light directional");
                format!(
                    "light {} directional {}",
                    b.rng.num(0.3, 1.0),
                    b.vec3(1.0).replace("0 0 0", "1 1 1")
                )
            }
            1 => {
                b.feature("light spot");
                format!(
                    "light {} spot {} 0 0 0 {} 20 40",
                    b.rng.num(0.5, 1.0),
                    b.vec3(8.0).replace("0 0 0", "5 5 5"),
                    b.rng.num(1.0, 10.0)
                )
            }
            _ => {
                b.feature("light point");
                format!("light {} point {}", b.rng.num(0.3, 1.0), b.vec3(10.0))
            }
        };
        b.out += &light;
        b.out += "\n";
    }
    for i in 0..b.rng.below(4) {
        let name = format!("s{i}");
        let def = b.surface_def(&name);
        b.out += &def;
        b.out += "\n";
        b.surfaces.push(name);
    }
    if b.rng.one_in(3) {
        b.feature("named object");
        let body = b.object(1);
        b.out += &format!("name thing list\n  {body}\nend\n");
        b.names.push("thing".into());
    }
    if b.rng.one_in(4) && !b.surfaces.is_empty() {
        b.feature("applysurf");
        let s = b.surfaces[0].clone();
        b.out += &format!("applysurf {s}\n");
    }
    b.out += &format!("sphere {radius} 0 0 0\n");
    for _ in 0..b.rng.below(4) {
        let o = b.object(0);
        b.out += &o;
        b.out += "\n";
    }
    b.finish()
}

/// The mistakes of almost-valid scenes, each a small edit of a valid
/// scene: some the original accepts (it drops a degenerate object with a
/// warning), most it rejects.
pub const MISTAKES: &[&str] = &[
    "undefined surface",
    "undefined object",
    "missing number",
    "misspelled keyword",
    "missing end",
    "extra end",
    "zero radius",
    "zero scale",
    "csg of one",
    "empty list",
    "surface redefined",
    "zero rotation axis",
    "flat triangle",
    "undefined macro",
    "unterminated if",
    "zero normal disc",
    "grid of zero",
    "error directive",
    "missing include",
];

/// An almost-valid scene: a valid one with one mistake appended.
pub fn almost_valid(rng: &mut Rng, kinds: Kinds) -> Generated {
    let mut g = valid(rng, kinds);
    let mistake = MISTAKES[rng.below(MISTAKES.len())];
    let line = match mistake {
        "undefined surface" => "sphere nosuch 1 0 0 0\n",
        "undefined object" => "object nosuch translate 1 0 0\n",
        "missing number" => "sphere 1 0 0\n",
        "misspelled keyword" => "spehre 1 0 0 0\n",
        "missing end" => "list sphere 0.5 1 1 1\n",
        "extra end" => "sphere 0.5 1 1 1 end\n",
        "zero radius" => "sphere 0 1 1 1\n",
        "zero scale" => "sphere 0.5 1 1 1 scale 0 1 1\n",
        "csg of one" => "union sphere 1 0 0 0 end\n",
        "empty list" => "list end\n",
        "surface redefined" => {
            "surface dup diffuse 1 0 0\nsurface dup diffuse 0 1 0\nsphere dup 0.3 2 0 0\n"
        }
        "zero rotation axis" => "sphere 0.5 1 1 1 rotate 0 0 0 30\n",
        "flat triangle" => "triangle 0 0 0 1 1 1 2 2 2\n",
        "undefined macro" => "sphere UNDEFINED 0 0 0\n",
        "unterminated if" => "#if 1\nsphere 0.5 1 1 1\n",
        "zero normal disc" => "disc 1 0 0 0 0 0 0\n",
        "error directive" => "#error stop here\n",
        "missing include" => "#include \"nosuch.h\"\n",
        _ => "grid 0 1 1 sphere 0.5 0 0 0 end\n",
    };
    g.text += line;
    g.mistake = Some(mistake);
    g
}

/// A scene that a `.glb` can carry exactly (spheres and untextured planes
/// come back as themselves, docs/import.md): spheres of surfaces with
/// ambient, diffuse, specular and reflection, translated or scaled alike
/// on every axis, a ground plane, point and directional lights.
pub fn spheres(rng: &mut Rng) -> Generated {
    let mut b = Builder {
        rng,
        out: String::new(),
        features: vec!["sphere"],
        surfaces: Vec::new(),
        names: Vec::new(),
        kinds: Kinds {
            textures: false,
            cpp: false,
        },
    };
    b.out += &format!(
        "eyep {} -9 {}\nlookp 0 0 0\nfov 45\n",
        b.rng.num(-3.0, 3.0),
        b.rng.num(1.0, 5.0)
    );
    let light = b.vec3(10.0);
    b.out += &format!("light {} point {light}\n", b.rng.num(0.5, 1.0));
    for i in 0..1 + b.rng.below(3) {
        let name = format!("s{i}");
        let mut def = format!("surface {name}");
        let (a, d) = (b.colour(), b.colour());
        def += &format!(" ambient {a} diffuse {d}");
        if b.rng.one_in(2) {
            let s = b.colour();
            def += &format!(" specular {s} specpow {}", b.rng.num(2.0, 50.0));
        }
        if b.rng.one_in(3) {
            b.feature("reflect");
            def += &format!(" reflect {}", b.rng.num(0.0, 1.0));
        }
        b.out += &def;
        b.out += "\n";
        b.surfaces.push(name);
    }
    if b.rng.one_in(2) {
        b.feature("plane");
        let s = b.surf();
        b.out += &format!("plane{s} 0 0 -1.5 0 0 1\n");
    }
    for _ in 0..1 + b.rng.below(4) {
        let s = b.surf();
        let c = b.vec3(2.0);
        let mut o = format!("sphere{s} {} {c}", b.rng.num(0.3, 1.2));
        if b.rng.one_in(3) {
            b.feature("transform");
            let k = b.rng.num(0.5, 1.5);
            o += &format!(" scale {k} {k} {k} translate {}", b.vec3(1.0));
        }
        b.out += &o;
        b.out += "\n";
    }
    b.finish()
}
