//! Weather files for the truth's atmosphere (`[truth.weather]`): a GRIB2 file or a table in
//! openap-top's convention, read into a [`grid::WeatherGrid`] and sampled along the route.

pub mod grib;
pub mod grid;
pub mod route;
pub mod table;
