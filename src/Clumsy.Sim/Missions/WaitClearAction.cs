namespace Clumsy.Sim.Missions;

/// <summary><c>waitClear</c>: <c>WaitForClearance</c>, standing still until the way ahead has been clear for a while.</summary>
internal sealed record WaitClearAction(
    int Index,
    string Name,
    IReadOnlyList<ConditionSpec> Until,
    double DistClear,
    double? HoldTime,
    double? StaleAfter,
    double? Timeout)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "waitClear";
}
