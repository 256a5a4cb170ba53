//! A linear-radiance RGB image.

use glam::Vec3;

use super::FilmError;

/// A linear-radiance RGB image: `data[y * width + x]`, row 0 at the top.
///
/// The fields are public for convenience; functions that take an `Image` check that
/// `data.len() == width × height` and return an error otherwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row-major, top row first.
    pub data: Vec<Vec3>,
}

impl Image {
    /// A black image of `width × height` pixels.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            data: vec![Vec3::ZERO; pixel_count(width, height)],
        }
    }

    /// An image from row-major, top-first pixels; fails if `data` does not hold `width × height`.
    pub fn from_data(width: u32, height: u32, data: Vec<Vec3>) -> Result<Image, FilmError> {
        let image = Image {
            width,
            height,
            data,
        };
        image.check()?;
        Ok(image)
    }

    /// The pixel at column `x`, row `y` (row 0 at the top).
    ///
    /// # Panics
    /// If `(x, y)` lies outside the image (a programming error, like slice indexing);
    /// use [`Image::try_get`] where coordinates come from outside.
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        match self.try_get(x, y) {
            Some(v) => v,
            None => panic!(
                "pixel ({x}, {y}) outside {}x{} image",
                self.width, self.height
            ),
        }
    }

    /// The pixel at `(x, y)`, or `None` outside the image.
    pub fn try_get(&self, x: u32, y: u32) -> Option<Vec3> {
        self.index(x, y).and_then(|i| self.data.get(i).copied())
    }

    /// Sets the pixel at `(x, y)`; returns `false` (and changes nothing) outside the image.
    pub fn set(&mut self, x: u32, y: u32, value: Vec3) -> bool {
        match self.index(x, y).and_then(|i| self.data.get_mut(i)) {
            Some(p) => {
                *p = value;
                true
            }
            None => false,
        }
    }

    /// Number of pixels whose value has a NaN or infinite component.
    pub fn non_finite_count(&self) -> usize {
        self.data.iter().filter(|v| !v.is_finite()).count()
    }

    /// Checks that `data` holds exactly `width × height` pixels.
    pub fn check(&self) -> Result<(), FilmError> {
        let expected = u64::from(self.width) * u64::from(self.height);
        if self.data.len() as u64 == expected {
            Ok(())
        } else {
            Err(FilmError::DataLength {
                width: self.width,
                height: self.height,
                expected,
                len: self.data.len(),
            })
        }
    }

    fn index(&self, x: u32, y: u32) -> Option<usize> {
        (x < self.width && y < self.height).then(|| y as usize * self.width as usize + x as usize)
    }
}

/// `width × height` as a `usize`.
pub(crate) fn pixel_count(width: u32, height: u32) -> usize {
    width as usize * height as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn get_set_row_major_top_first() {
        let mut im = Image::new(3, 2);
        assert!(im.set(2, 1, Vec3::new(1.0, 2.0, 3.0)));
        assert_eq!(im.data[5], Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(im.get(2, 1), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(im.get(0, 0), Vec3::ZERO);
        assert!(!im.set(3, 0, Vec3::ONE));
        assert_eq!(im.try_get(0, 2), None);
    }

    #[test]
    fn from_data_checks_length() {
        assert!(Image::from_data(2, 2, vec![Vec3::ZERO; 4]).is_ok());
        let err = Image::from_data(2, 2, vec![Vec3::ZERO; 3]).unwrap_err();
        assert!(err.to_string().contains("2x2"), "{err}");
    }
}
