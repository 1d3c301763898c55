namespace Clumsy.Sim.Missions;

/// <summary><c>steer</c>: <c>SteerTo</c>, turning the wheel with the vehicle standing.</summary>
internal sealed record SteerAction(int Index, string Name, IReadOnlyList<ConditionSpec> Until, double Angle, double? Tolerance, double? Timeout)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "steer";
}
