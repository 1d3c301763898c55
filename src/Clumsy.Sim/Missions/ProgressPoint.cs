namespace Clumsy.Sim.Missions;

/// <summary>The part of a mission running now.</summary>
/// <param name="Row">The row's index.</param>
/// <param name="RowName">The row's name.</param>
/// <param name="Action">The action's index.</param>
/// <param name="ActionName">The action's name.</param>
/// <param name="Phase">The part of the action (<c>line</c>, <c>waitClear #1</c>, …).</param>
internal sealed record ProgressPoint(int Row, string RowName, int Action, string ActionName, string Phase);
