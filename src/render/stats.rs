//! Ray and intersection statistics, rayshade style.

/// Counters of one thread; summed at the end.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub eye_rays: u64,
    pub shadow_rays: u64,
    pub reflected_rays: u64,
    pub refracted_rays: u64,
    pub cache_hits: u64,
    pub cache_tests: u64,
    pub bv_tests: u64,
    /// Per primitive kind (see `Prim::kind_index`): tests and hits.
    pub prim_tests: [u64; 11],
    pub prim_hits: [u64; 11],
    pub supersampled: u64,
}

pub const KIND_NAMES: [&str; 11] = [
    "sphere",
    "box",
    "torus",
    "blob",
    "cylinder",
    "cone",
    "disc",
    "plane",
    "triangle",
    "polygon",
    "heightfield",
];

impl Stats {
    pub fn add(&mut self, o: &Stats) {
        self.eye_rays += o.eye_rays;
        self.shadow_rays += o.shadow_rays;
        self.reflected_rays += o.reflected_rays;
        self.refracted_rays += o.refracted_rays;
        self.cache_hits += o.cache_hits;
        self.cache_tests += o.cache_tests;
        self.bv_tests += o.bv_tests;
        for i in 0..11 {
            self.prim_tests[i] += o.prim_tests[i];
            self.prim_hits[i] += o.prim_hits[i];
        }
        self.supersampled += o.supersampled;
    }

    pub fn total_rays(&self) -> u64 {
        self.eye_rays + self.shadow_rays + self.reflected_rays + self.refracted_rays
    }

    /// The report printed by `--stats` and the drop-in mode.
    pub fn report(&self, seconds: f64) -> String {
        let mut s = String::new();
        let total = self.total_rays();
        s.push_str(&format!("Eye rays:\t\t{}\n", self.eye_rays));
        s.push_str(&format!(
            "Shadow rays:\t\t{} ({} cache hits of {} tests)\n",
            self.shadow_rays, self.cache_hits, self.cache_tests
        ));
        s.push_str(&format!("Reflected rays:\t\t{}\n", self.reflected_rays));
        s.push_str(&format!("Refracted rays:\t\t{}\n", self.refracted_rays));
        s.push_str(&format!("Total rays:\t\t{total}\n"));
        s.push_str(&format!("Supersampled pixels:\t{}\n", self.supersampled));
        s.push_str(&format!("B.V. tests:\t\t{}\n", self.bv_tests));
        let tests: u64 = self.prim_tests.iter().sum();
        let hits: u64 = self.prim_hits.iter().sum();
        s.push_str(&format!("Intersection tests:\t{tests} ({hits} hit)\n"));
        for i in 0..11 {
            if self.prim_tests[i] > 0 {
                s.push_str(&format!(
                    "  {}:\t\t{} ({} hit)\n",
                    KIND_NAMES[i], self.prim_tests[i], self.prim_hits[i]
                ));
            }
        }
        let rate = if seconds > 0.0 {
            total as f64 / seconds
        } else {
            0.0
        };
        s.push_str(&format!(
            "Total time:\t\t{seconds:.3} s ({:.3} Mrays/s)\n",
            rate / 1e6
        ));
        s
    }
}
