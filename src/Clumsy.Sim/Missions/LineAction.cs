namespace Clumsy.Sim.Missions;

/// <summary>
/// <c>line</c>: <c>SteeringLineFollowing</c> from src to dst. Tuning values left null take the
/// movement's defaults.
/// </summary>
internal sealed record LineAction(
    int Index,
    string Name,
    IReadOnlyList<ConditionSpec> Until,
    double SrcX,
    double SrcY,
    double DstX,
    double DstY,
    double BaseSpeed,
    double? Acceleration,
    double? Deceleration,
    double? Lookahead,
    double? MaxSteer,
    double? GoalTolerance,
    double? CreepSpeed,
    double? Wheelbase,
    ObstacleRecovery? OnObstacle)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "line";
}
