namespace Clumsy.Sim.Missions;

/// <summary>One queue row.</summary>
/// <param name="Index">Its position, 0-based.</param>
/// <param name="Name">Its name.</param>
/// <param name="Actions">Its actions, in order; never empty.</param>
internal sealed record RowSpec(int Index, string Name, IReadOnlyList<ActionSpec> Actions);
