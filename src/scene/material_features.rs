//! `Material`'s side of the table of material features (src/features.rs): which
//! features a material uses, and their factors as MaterialUb and PathMaterial hold them.

use super::Material;

impl Material {
    /// Whether the material uses feature `name` of the table of material features
    /// (src/features.rs): its switch is then on in the material's pipeline.
    pub fn has_feature(&self, name: &str) -> bool {
        match name {
            // A transmissive or iridescent material shades its dielectric by the same code
            // (its diffuse share is what either transmission scales, its f0s what the film
            // moves).
            "dielectric" => self.has_own_feature(name) || self.has_transmission() || self.iridescence.factor > 0.0 || self.diffuse_transmission.factor > 0.0,
            _ => self.has_own_feature(name),
        }
    }

    /// Whether the material has feature `name`'s own data (for the dielectric: an IOR or a
    /// specular other than the default), not counting the features that share its code:
    /// the path tracer's frame bits (render/path/mod.rs), whose lobes read that data alone.
    pub fn has_own_feature(&self, name: &str) -> bool {
        match name {
            "dielectric" => self.has_dielectric_params(),
            "clearcoat" => self.has_clearcoat(),
            "sheen" => self.has_sheen(),
            "transmission" => self.has_transmission(),
            "anisotropy" => self.anisotropy_strength > 0.0,
            "iridescence" => self.iridescence.factor > 0.0,
            "diffuse transmission" => self.diffuse_transmission.factor > 0.0,
            _ => false,
        }
    }

    /// Every feature's factors in the table's order, one vec4 for each of its `params`
    /// names: the raster's MaterialUb.params and the path tracer's PathMaterial.features.
    pub fn packed_params(&self) -> [[f32; 4]; crate::features::PARAMS] {
        let mut out = [[0.0; 4]; crate::features::PARAMS];
        let mut k = 0;
        for f in &crate::features::FEATURES {
            let values = self.feature_params(f.name);
            debug_assert_eq!(values.len(), f.params.len(), "{}: Material::feature_params gives {} vec4s, the table names {}", f.name, values.len(), f.params.len());
            for (dst, v) in out[k..k + f.params.len()].iter_mut().zip(values) {
                *dst = v;
            }
            k += f.params.len();
        }
        out
    }

    /// The factors of feature `name` as MaterialUb holds them (one vec4 for each of the
    /// table's `params` names).
    pub fn feature_params(&self, name: &str) -> Vec<[f32; 4]> {
        match name {
            "dielectric" => {
                let c = self.specular_color;
                vec![[c[0], c[1], c[2], self.specular_weight], [self.ior, 0.0, 0.0, 0.0]]
            }
            "clearcoat" => vec![[self.clearcoat_factor, self.clearcoat_roughness_factor, self.clearcoat_normal_scale, if self.clearcoat_normal.is_some() { 1.0 } else { 0.0 }]],
            "sheen" => {
                let s = self.sheen_color_factor;
                vec![[s[0], s[1], s[2], self.sheen_roughness_factor]]
            }
            // MATERIAL_TRANSMISSION: factor, thickness factor (0: thin-walled), attenuation
            // distance (0: none), dispersion; MATERIAL_VOLUME: attenuation colour.
            "transmission" => {
                let t = &self.transmission;
                let (thickness, distance, color) = t.volume.map_or((0.0, 0.0, [1.0; 3]), |v| (v.thickness_factor, if v.attenuation_distance.is_finite() { v.attenuation_distance } else { 0.0 }, v.attenuation_color));
                vec![[t.factor, thickness, distance, t.dispersion], [color[0], color[1], color[2], 0.0]]
            }
            // MATERIAL_ANISOTROPY: strength, the rotation's cosine and sine, 1 with a texture.
            // MATERIAL_IRIDESCENCE: factor, the film's IOR, thickness minimum and maximum (nm;
            // negated without a thickness texture: the maximum is then the thickness).
            "iridescence" => {
                let i = self.iridescence;
                vec![[i.factor, i.ior, i.thickness_min, if self.iridescence_thickness_map.is_some() { i.thickness_max } else { -i.thickness_max }]]
            }
            "anisotropy" => vec![[self.anisotropy_strength, self.anisotropy_rotation.cos(), self.anisotropy_rotation.sin(), if self.anisotropy_map.is_some() { 1.0 } else { 0.0 }]],
            // MATERIAL_DIFFUSE_TRANSMISSION: the factor, then the colour.
            "diffuse transmission" => {
                let d = self.diffuse_transmission;
                vec![[d.factor, d.color[0], d.color[1], d.color[2]]]
            }
            _ => Vec::new(),
        }
    }

    /// The features the material uses, as bits in `features::FEATURES` order.
    pub fn feature_bits(&self) -> u32 {
        crate::features::FEATURES.iter().enumerate().filter(|(_, f)| f.spec.is_some() && self.has_feature(f.name)).fold(0, |bits, (k, _)| bits | 1 << k)
    }

    /// Whether the material transmits (KHR_materials_transmission with a factor above 0).
    pub fn has_transmission(&self) -> bool {
        self.transmission.factor > 0.0
    }

    /// Whether the material has a KHR_materials_sheen layer.
    pub fn has_sheen(&self) -> bool {
        self.sheen_color_factor.iter().any(|&c| c > 0.0)
    }

    /// Whether the material has a KHR_materials_clearcoat layer.
    pub fn has_clearcoat(&self) -> bool {
        self.clearcoat_factor > 0.0
    }

    /// Whether the dielectric differs from glTF's default (IOR 1.5, white, weight 1).
    pub fn has_dielectric_params(&self) -> bool {
        self.ior != 1.5 || self.specular_color != [1.0; 3] || self.specular_weight != 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::Material;

    /// Every feature of the table (src/features.rs) that has a switch is known to
    /// Material by name, and gives as many MaterialUb vec4s as the table names: a name
    /// the match in `has_feature` or `feature_params` misses would silently turn the
    /// feature off or leave its factors zero.
    #[test]
    fn material_knows_every_feature_of_the_table() {
        let mut m = Material::default();
        m.ior = 1.4;
        m.clearcoat_factor = 0.5;
        m.sheen_color_factor = [0.5; 3];
        m.transmission.factor = 0.5;
        m.anisotropy_strength = 0.5;
        m.iridescence.factor = 0.5;
        m.diffuse_transmission.factor = 0.5;
        for f in crate::features::FEATURES.iter().filter(|f| f.spec.is_some()) {
            assert!(m.has_feature(f.name), "Material::has_feature does not know '{}'", f.name);
            assert_eq!(m.feature_params(f.name).len(), f.params.len(), "Material::feature_params of '{}'", f.name);
        }
        assert_eq!(Material::default().feature_bits(), 0, "a default material uses no feature");
    }
}
