namespace Clumsy.Sim.Missions;

/// <summary>One action of a row: a movement, run as one (or, with recovery, several) DriveTasks.</summary>
/// <param name="Index">Its position in the row, 0-based.</param>
/// <param name="Name">Its name for the progress display and the summary.</param>
/// <param name="Until">Stop conditions polled beside the movement (<c>DoUntil</c>), in order; ids 1, 2, ….</param>
internal abstract record ActionSpec(int Index, string Name, IReadOnlyList<ConditionSpec> Until)
{
    /// <summary>The action's type as written in the file.</summary>
    public abstract string Type { get; }
}
