namespace Clumsy.Dashboard;

/// <summary>What changes seldom about a vehicle: its footprint, the paths planned for it, the obstacles.</summary>
public sealed class VehicleScene
{
    /// <summary>The vehicle's wheelbase, mm (the reference point is the rear axle).</summary>
    public double Wheelbase { get; init; } = 1000;

    /// <summary>How far the body reaches ahead of the front axle, mm.</summary>
    public double FrontOverhang { get; init; } = 300;

    /// <summary>How far the body reaches behind the rear axle, mm.</summary>
    public double RearOverhang { get; init; } = 300;

    /// <summary>The body's width, mm.</summary>
    public double Width { get; init; } = 800;

    /// <summary>The paths planned for the vehicle.</summary>
    public IReadOnlyList<DashboardPath> Paths { get; init; } = [];

    /// <summary>The obstacles the vehicle knows of.</summary>
    public IReadOnlyList<DashboardObstacle> Obstacles { get; init; } = [];
}
