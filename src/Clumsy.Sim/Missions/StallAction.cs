namespace Clumsy.Sim.Missions;

/// <summary><c>stall</c> (a test action): drives, then blocks inside <c>MoveNext()</c>, which the watchdog must catch.</summary>
internal sealed record StallAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, double Speed, double After, double Duration)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "stall";
}
