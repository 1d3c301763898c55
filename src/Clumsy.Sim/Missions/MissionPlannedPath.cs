using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>The path one action of a mission plans.</summary>
public sealed class MissionPlannedPath
{
    /// <summary>Creates the entry.</summary>
    /// <param name="row">The row's index.</param>
    /// <param name="action">The action's index within the row.</param>
    /// <param name="path">The planned path.</param>
    /// <exception cref="ArgumentNullException"><paramref name="path"/> is null.</exception>
    public MissionPlannedPath(int row, int action, AgvPath path)
    {
        ArgumentNullException.ThrowIfNull(path);
        Row = row;
        Action = action;
        Path = path;
    }

    /// <summary>The row's index.</summary>
    public int Row { get; }

    /// <summary>The action's index within the row.</summary>
    public int Action { get; }

    /// <summary>The planned path, mm.</summary>
    public AgvPath Path { get; }
}
