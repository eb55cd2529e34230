//! A [`Camera`] that serves a sequence of images in order: the PNG files of
//! a folder (sorted by name), an explicit list of files, or images already
//! in memory. With it a recorded run's frames go back through the cell, and
//! a vision pipeline can be tested on a folder of photos.
//!
//! Each frame carries a sequence number (1, 2, 3, … counting every frame
//! served, loops included) and a timestamp of `sequence × interval` on a
//! clock that starts at zero. At the end the camera either stops (every
//! later capture is [`SequenceError::Ended`], kind
//! [`ErrorKind::Disconnected`]) or starts again from the first image.
//!
//! ```
//! use image::GrayImage;
//! use vgr_drivers::image_sequence::{AtEnd, ImageSequence};
//! use vgr_hal::{Camera, Error as _, ErrorKind};
//!
//! let frames = vec![GrayImage::new(4, 3), GrayImage::from_pixel(4, 3, image::Luma([200]))];
//! let mut camera = ImageSequence::from_images(frames).at_end(AtEnd::Stop);
//! assert_eq!(camera.capture()?.sequence, 1);
//! let second = camera.capture()?;
//! assert_eq!((second.sequence, second.image.get_pixel(0, 0)[0]), (2, 200));
//! assert_eq!(camera.capture().unwrap_err().kind(), ErrorKind::Disconnected);
//! # Ok::<(), vgr_drivers::image_sequence::SequenceError>(())
//! ```

use std::path::{Path, PathBuf};
use std::time::Duration;

use image::GrayImage;
use thiserror::Error;
use vgr_hal::{Camera, ErrorKind, ErrorType, Frame};

/// What the camera does after the last image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AtEnd {
    /// Every later capture fails with [`SequenceError::Ended`]. The default.
    #[default]
    Stop,
    /// Start again from the first image (sequence numbers keep growing).
    Loop,
}

/// Why an image-sequence camera could not deliver a frame.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SequenceError {
    /// The folder could not be listed.
    #[error("listing {path}: {source}")]
    Folder {
        /// The folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The folder holds no PNG file, or the list is empty.
    #[error("no images in {0}")]
    Empty(String),
    /// A file could not be read or decoded.
    #[error("reading {path}: {source}")]
    Image {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: image::ImageError,
    },
    /// Every image has been served and the camera is set to [`AtEnd::Stop`].
    #[error("the sequence ended after {served} frames")]
    Ended {
        /// Frames served.
        served: u64,
    },
}

impl vgr_hal::Error for SequenceError {
    fn kind(&self) -> ErrorKind {
        match self {
            // The stream is over: for the cell, the same as a camera unplugged.
            SequenceError::Ended { .. } => ErrorKind::Disconnected,
            SequenceError::Folder { .. }
            | SequenceError::Empty(_)
            | SequenceError::Image { .. } => ErrorKind::Other,
        }
    }
}

/// Where the images come from.
#[derive(Debug, Clone)]
enum Source {
    /// Files, decoded one at a time as they are served.
    Files(Vec<PathBuf>),
    /// Decoded images.
    Images(Vec<GrayImage>),
}

impl Source {
    fn len(&self) -> usize {
        match self {
            Source::Files(f) => f.len(),
            Source::Images(i) => i.len(),
        }
    }
}

/// A camera over a sequence of images; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct ImageSequence {
    source: Source,
    next: usize,
    served: u64,
    at_end: AtEnd,
    interval: Duration,
}

/// The default frame interval: 30 frames per second.
pub const DEFAULT_INTERVAL: Duration = Duration::from_nanos(33_333_333);

impl ImageSequence {
    /// The PNG files of `folder` (extension `png`, any case), in the order of
    /// their file names; sub-folders and other files are ignored.
    pub fn from_folder(folder: impl AsRef<Path>) -> Result<Self, SequenceError> {
        let folder = folder.as_ref();
        let listing = std::fs::read_dir(folder).map_err(|source| SequenceError::Folder {
            path: folder.to_path_buf(),
            source,
        })?;
        let mut files = Vec::new();
        for entry in listing {
            let entry = entry.map_err(|source| SequenceError::Folder {
                path: folder.to_path_buf(),
                source,
            })?;
            let path = entry.path();
            let is_png = path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("png"));
            if is_png && path.is_file() {
                files.push(path);
            }
        }
        files.sort();
        if files.is_empty() {
            return Err(SequenceError::Empty(folder.display().to_string()));
        }
        Ok(Self::new(Source::Files(files)))
    }

    /// These files, in this order (any format the `image` build decodes:
    /// PNG in vgr's). Fails only on an empty list; a file that cannot be
    /// read fails the capture that reaches it.
    pub fn from_files(files: Vec<PathBuf>) -> Result<Self, SequenceError> {
        if files.is_empty() {
            return Err(SequenceError::Empty("the file list".into()));
        }
        Ok(Self::new(Source::Files(files)))
    }

    /// Images already decoded. An empty list makes a camera whose first
    /// capture reports [`SequenceError::Ended`].
    pub fn from_images(images: Vec<GrayImage>) -> Self {
        Self::new(Source::Images(images))
    }

    fn new(source: Source) -> Self {
        Self {
            source,
            next: 0,
            served: 0,
            at_end: AtEnd::Stop,
            interval: DEFAULT_INTERVAL,
        }
    }

    /// Stop or loop after the last image.
    #[must_use]
    pub fn at_end(mut self, at_end: AtEnd) -> Self {
        self.at_end = at_end;
        self
    }

    /// The time between frames on the camera's clock (timestamps are
    /// `sequence × interval`). Default [`DEFAULT_INTERVAL`].
    #[must_use]
    pub fn with_interval(mut self, interval: Duration) -> Self {
        self.interval = interval;
        self
    }

    /// Images in one pass of the sequence.
    pub fn len(&self) -> usize {
        self.source.len()
    }

    /// True when there is no image at all.
    pub fn is_empty(&self) -> bool {
        self.source.len() == 0
    }

    /// Frames served so far.
    pub fn served(&self) -> u64 {
        self.served
    }

    /// Starts again from the first image (sequence numbers keep growing).
    pub fn rewind(&mut self) {
        self.next = 0;
    }
}

impl ErrorType for ImageSequence {
    type Error = SequenceError;
}

impl Camera for ImageSequence {
    fn capture(&mut self) -> Result<Frame, SequenceError> {
        let len = self.source.len();
        if self.next >= len {
            if self.at_end == AtEnd::Loop && len > 0 {
                self.next = 0;
            } else {
                return Err(SequenceError::Ended {
                    served: self.served,
                });
            }
        }
        let image = match &self.source {
            Source::Images(images) => images[self.next].clone(),
            Source::Files(files) => {
                let path = &files[self.next];
                image::open(path)
                    .map_err(|source| SequenceError::Image {
                        path: path.clone(),
                        source,
                    })?
                    .into_luma8()
            }
        };
        self.next += 1;
        self.served += 1;
        let ticks = u32::try_from(self.served).unwrap_or(u32::MAX);
        Ok(Frame {
            image,
            sequence: self.served,
            timestamp: self.interval.checked_mul(ticks),
        })
    }
}
