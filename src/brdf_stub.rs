//! TEMPORARY STUB so the core builds; the BRDF owner replaces this file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShadingModel { Lambert, Simple, Disney, Standard }
impl ShadingModel {
    pub fn id(self) -> u32 { match self { ShadingModel::Lambert => 0, ShadingModel::Simple => 1, ShadingModel::Disney => 2, ShadingModel::Standard => 3 } }
}
impl std::str::FromStr for ShadingModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s { "lambert" | "07_01" => Ok(ShadingModel::Lambert), "simple" | "07_02" => Ok(ShadingModel::Simple), "disney" | "07_03" => Ok(ShadingModel::Disney), "standard" => Ok(ShadingModel::Standard), _ => Err(format!("unknown shading model '{s}'")) }
    }
}
