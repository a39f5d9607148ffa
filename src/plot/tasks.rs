//! The figures of one plot as an ordered list of slots, drawn on the rayon pool.
//!
//! The stages of [`super::plot_results_with`] run in their fixed order and, instead of
//! drawing at once, append to an [`Out`]: a missing entry or a note (known at once), a
//! figure already built (rendered later), or a task that reads its data, builds its
//! figures and renders them (everything later). [`Out::finish`] runs the tasks and renders
//! on the current rayon pool (`into_par_iter`, collected in slot order) and flattens the
//! results in slot order, so the lists of figures, missing entries and notes (hence the
//! report) are those a one-by-one drawing gives, whatever the thread count; a figure's
//! files depend only on the figure. The figures' files are staged by the tasks and
//! committed together at the end ([`super::canvas::commit`]). The first I/O error in slot
//! order is returned, after every task has run (and nothing is committed then).

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::canvas::{commit, discard, render_staged, Draw, RenderError, Staged};
use super::{Figure, Missing};
use crate::Result;

/// One result of a slot.
enum Entry {
    Figure(Figure),
    Missing(Missing),
    Note(String),
}

/// Work deferred to [`Out::finish`]: fills a [`Sink`].
type Task<'a> = Box<dyn FnOnce(&mut Sink) -> Result<()> + Send + 'a>;

enum Slot<'a> {
    Done(Entry),
    Later(Task<'a>),
}

/// Where a task puts its figures (rendered at once, on the task's thread), missing
/// entries and notes.
pub(super) struct Sink<'d> {
    dir: &'d Path,
    entries: Vec<Entry>,
    staged: Staged,
}

impl Sink<'_> {
    pub fn miss(&mut self, figure: impl Into<String>, reason: impl Into<String>) {
        self.entries.push(Entry::Missing(Missing {
            figure: figure.into(),
            reason: reason.into(),
        }));
    }

    pub fn note(&mut self, note: impl Into<String>) {
        self.entries.push(Entry::Note(note.into()));
    }

    /// Renders `fig` now (its files staged, committed by [`Out::finish`]); a drawing
    /// failure becomes a missing entry, an I/O failure an error.
    pub fn draw(
        &mut self,
        fig: &impl Draw,
        name: String,
        title: String,
        caption: String,
        section: &'static str,
    ) -> Result<()> {
        match render_staged(fig, self.dir, &name) {
            Ok(files) => {
                self.staged.extend(files);
                self.entries.push(Entry::Figure(Figure {
                    png: self.dir.join(format!("{name}.png")),
                    svg: self.dir.join(format!("{name}.svg")),
                    size: fig.size(),
                    name,
                    title,
                    caption,
                    section,
                }));
                Ok(())
            }
            Err(RenderError::Draw(why)) => {
                self.miss(title, format!("drawing failed: {why}"));
                Ok(())
            }
            Err(RenderError::Io(e)) => Err(e),
        }
    }
}

/// The slots of a plot, in report order.
pub(super) struct Out<'a> {
    dir: PathBuf,
    slots: Vec<Slot<'a>>,
}

/// What [`Out::finish`] gives: figures, missing entries and notes, each in slot order.
pub(super) type Drawn = (Vec<Figure>, Vec<Missing>, Vec<String>);

impl<'a> Out<'a> {
    /// Slots whose figures go into the folder `dir`.
    pub fn new(dir: &Path) -> Self {
        Out {
            dir: dir.to_path_buf(),
            slots: Vec::new(),
        }
    }

    pub fn miss(&mut self, figure: impl Into<String>, reason: impl Into<String>) {
        self.slots.push(Slot::Done(Entry::Missing(Missing {
            figure: figure.into(),
            reason: reason.into(),
        })));
    }

    pub fn note(&mut self, note: impl Into<String>) {
        self.slots.push(Slot::Done(Entry::Note(note.into())));
    }

    /// A figure built, rendered by [`Out::finish`] ([`Sink::draw`]).
    pub fn draw(
        &mut self,
        fig: impl Draw + Send + 'a,
        name: String,
        title: String,
        caption: String,
        section: &'static str,
    ) {
        self.task(move |s| s.draw(&fig, name, title, caption, section));
    }

    /// Work that reads, builds and draws, run by [`Out::finish`].
    pub fn task(&mut self, task: impl FnOnce(&mut Sink) -> Result<()> + Send + 'a) {
        self.slots.push(Slot::Later(Box::new(task)));
    }

    /// Runs the tasks on the current rayon pool; see the module docs.
    pub fn finish(self) -> Result<Drawn> {
        let dir = self.dir.as_path();
        let mut done: Vec<(Result<()>, Vec<Entry>, Staged)> = self
            .slots
            .into_par_iter()
            .map(|slot| match slot {
                Slot::Done(e) => (Ok(()), vec![e], Vec::new()),
                Slot::Later(task) => {
                    let mut sink = Sink {
                        dir,
                        entries: Vec::new(),
                        staged: Vec::new(),
                    };
                    let r = task(&mut sink);
                    (r, sink.entries, sink.staged)
                }
            })
            .collect();
        let staged: Staged = done.iter().flat_map(|d| d.2.iter().cloned()).collect();
        let first_error = done
            .iter_mut()
            .find_map(|d| std::mem::replace(&mut d.0, Ok(())).err());
        if let Some(e) = first_error {
            discard(&staged);
            return Err(e);
        }
        commit(staged)?;
        let (mut figures, mut missing, mut notes) = (Vec::new(), Vec::new(), Vec::new());
        for (_, entries, _) in done {
            for e in entries {
                match e {
                    Entry::Figure(f) => figures.push(f),
                    Entry::Missing(m) => missing.push(m),
                    Entry::Note(n) => notes.push(n),
                }
            }
        }
        Ok((figures, missing, notes))
    }
}
