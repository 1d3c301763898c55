namespace Clumsy.Sim.Missions;

/// <summary>How a mission run shows its progress.</summary>
public enum ProgressMode
{
    /// <summary>Nothing while it runs; the summary only.</summary>
    None,

    /// <summary>Plain lines: one per row and action transition and a status line every few seconds of mission time (for logs and pipes).</summary>
    Plain,

    /// <summary>Transition lines and one status line updated in place, at most five times a second (for a terminal).</summary>
    Live,
}
