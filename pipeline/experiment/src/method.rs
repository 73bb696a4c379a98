//! The four methods the experiment compares, and a value per method.

use serde::{Deserialize, Serialize};

/// Who played an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// The policy that imitated shortest paths.
    IlShortestPath,
    /// The policy that imitated the explorer.
    IlExplorer,
    /// The shortest-path demonstrator itself.
    ShortestPathDemonstrator,
    /// The explorer itself.
    ExplorerDemonstrator,
}

impl Method {
    /// The four, in the table's order.
    pub const ALL: [Method; 4] = [
        Method::IlShortestPath,
        Method::IlExplorer,
        Method::ShortestPathDemonstrator,
        Method::ExplorerDemonstrator,
    ];

    /// The key in `metrics.json`.
    pub fn key(self) -> &'static str {
        match self {
            Method::IlShortestPath => "il_shortest_path",
            Method::IlExplorer => "il_explorer",
            Method::ShortestPathDemonstrator => "shortest_path_demonstrator",
            Method::ExplorerDemonstrator => "explorer_demonstrator",
        }
    }

    /// The name in reports.
    pub fn label(self) -> &'static str {
        match self {
            Method::IlShortestPath => "IL on shortest paths",
            Method::IlExplorer => "IL on explorer demonstrations",
            Method::ShortestPathDemonstrator => "shortest-path demonstrator",
            Method::ExplorerDemonstrator => "explorer demonstrator",
        }
    }

    /// The name in reports of a run whose explorer source was people's
    /// demonstrations (`human`): the explorer's imitator is theirs.
    ///
    /// ```
    /// use homeseek_experiment::Method;
    /// assert_eq!(Method::IlExplorer.label_for(true), "IL on human demonstrations");
    /// assert_eq!(Method::ExplorerDemonstrator.label_for(true), "explorer demonstrator");
    /// ```
    pub fn label_for(self, human: bool) -> &'static str {
        match (self, human) {
            (Method::IlExplorer, true) => "IL on human demonstrations",
            _ => self.label(),
        }
    }
}

/// The demonstrations a policy imitates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Source {
    /// Shortest paths to the nearest goal view point.
    ShortestPath,
    /// The frontier explorer (the stand-in for human demonstrations).
    Explorer,
}

impl Source {
    /// Both, shortest paths first (the order they are trained in).
    pub const ALL: [Source; 2] = [Source::ShortestPath, Source::Explorer];

    /// The key in `metrics.json` and the checkpoint folder's name.
    pub fn key(self) -> &'static str {
        match self {
            Source::ShortestPath => "shortest_path",
            Source::Explorer => "explorer",
        }
    }

    /// The imitator of this source.
    pub fn imitator(self) -> Method {
        match self {
            Source::ShortestPath => Method::IlShortestPath,
            Source::Explorer => Method::IlExplorer,
        }
    }

    /// The short name on progress bars.
    pub fn short(self) -> &'static str {
        match self {
            Source::ShortestPath => "IL-SP",
            Source::Explorer => "IL-EX",
        }
    }
}

/// One value per [`Method`], serialized under the methods' keys.
///
/// ```
/// use homeseek_experiment::{Method, PerMethod};
///
/// let steps = PerMethod::from_fn(|m| m.key().len());
/// assert_eq!(steps[Method::IlExplorer], "il_explorer".len());
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PerMethod<T> {
    /// IL on shortest-path demonstrations.
    pub il_shortest_path: T,
    /// IL on explorer demonstrations.
    pub il_explorer: T,
    /// The shortest-path demonstrator.
    pub shortest_path_demonstrator: T,
    /// The explorer.
    pub explorer_demonstrator: T,
}

impl<T> PerMethod<T> {
    /// A value for each method.
    pub fn from_fn(mut f: impl FnMut(Method) -> T) -> Self {
        PerMethod {
            il_shortest_path: f(Method::IlShortestPath),
            il_explorer: f(Method::IlExplorer),
            shortest_path_demonstrator: f(Method::ShortestPathDemonstrator),
            explorer_demonstrator: f(Method::ExplorerDemonstrator),
        }
    }

    /// The methods and their values, in the table's order.
    pub fn iter(&self) -> impl Iterator<Item = (Method, &T)> {
        Method::ALL.into_iter().map(move |m| (m, &self[m]))
    }
}

impl<T> core::ops::Index<Method> for PerMethod<T> {
    type Output = T;
    fn index(&self, m: Method) -> &T {
        match m {
            Method::IlShortestPath => &self.il_shortest_path,
            Method::IlExplorer => &self.il_explorer,
            Method::ShortestPathDemonstrator => &self.shortest_path_demonstrator,
            Method::ExplorerDemonstrator => &self.explorer_demonstrator,
        }
    }
}

impl<T> core::ops::IndexMut<Method> for PerMethod<T> {
    fn index_mut(&mut self, m: Method) -> &mut T {
        match m {
            Method::IlShortestPath => &mut self.il_shortest_path,
            Method::IlExplorer => &mut self.il_explorer,
            Method::ShortestPathDemonstrator => &mut self.shortest_path_demonstrator,
            Method::ExplorerDemonstrator => &mut self.explorer_demonstrator,
        }
    }
}
