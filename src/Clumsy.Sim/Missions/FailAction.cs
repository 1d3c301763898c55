namespace Clumsy.Sim.Missions;

/// <summary><c>fail</c> (a test action): drives (or stands), then throws.</summary>
internal sealed record FailAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, string Message, double Speed, double After)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "fail";
}
