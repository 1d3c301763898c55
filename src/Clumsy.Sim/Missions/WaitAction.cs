namespace Clumsy.Sim.Missions;

/// <summary><c>wait</c>: <c>TimedWait</c>, standing still for a duration.</summary>
internal sealed record WaitAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, double Duration)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "wait";
}
