using System.Globalization;

namespace Clumsy.Sim;

/// <summary>
/// The parameters of a <see cref="SimulatedVehicle"/>: geometry, actuator limits and lag, sensor
/// noise, the random seed, the physics step and the start pose. Every property has a documented
/// default and range; <see cref="SimulatedVehicle"/> checks them all once, in its constructor, and
/// refuses out-of-range values with one exception that lists every problem.
/// </summary>
/// <remarks>Units: mm, mm/s, mm/s², rad, rad/s; time constants in seconds, the physics step in ms.</remarks>
public sealed record SimulatedVehicleOptions
{
    /// <summary>The defaults.</summary>
    public static SimulatedVehicleOptions Default { get; } = new();

    /// <summary>Distance from the rear axle (the pose's reference point) to the steered drive wheel, mm. Default 1000; 100 – 20000.</summary>
    public double Wheelbase { get; init; } = 1000;

    /// <summary>Width of the vehicle (its footprint and the obstacle sensor's corridor), mm. Default 800; 100 – 10000.</summary>
    public double Width { get; init; } = 800;

    /// <summary>How far the body reaches in front of the steered wheel, mm (the front sensor sits there). Default 300; 0 – 10000.</summary>
    public double FrontOverhang { get; init; } = 300;

    /// <summary>How far the body reaches behind the rear axle, mm (the rear sensor sits there). Default 300; 0 – 10000.</summary>
    public double RearOverhang { get; init; } = 300;

    /// <summary>Largest drive-wheel speed, mm/s; commands beyond it are clipped. Default 2000; 1 – 20000.</summary>
    public double MaxSpeed { get; init; } = 2000;

    /// <summary>Largest rate at which the wheel speed grows in magnitude, mm/s². Default 600; 1 – 50000.</summary>
    public double MaxAcceleration { get; init; } = 600;

    /// <summary>The braking limit: largest rate at which the wheel speed shrinks in magnitude, mm/s². Default 1000; 1 – 50000.</summary>
    public double MaxDeceleration { get; init; } = 1000;

    /// <summary>Largest steering angle either way, rad; commands beyond it are clipped. Default 1.45; 0.01 – π/2.</summary>
    public double MaxSteeringAngle { get; init; } = 1.45;

    /// <summary>Largest steering rate, rad/s. Default 2; 0.01 – 100.</summary>
    public double MaxSteeringRate { get; init; } = 2;

    /// <summary>First-order time constant of the speed response, s (0: none; the rate limits still apply). Default 0.08; 0 – 10.</summary>
    public double SpeedLag { get; init; } = 0.08;

    /// <summary>
    /// Below this speed a drive commanded to zero brakes at <see cref="MaxDeceleration"/> to a
    /// standstill instead of following its first-order lag (which would creep on for ever), mm/s.
    /// Default 1; 0 – 100.
    /// </summary>
    public double StandstillSpeed { get; init; } = 1;

    /// <summary>First-order time constant of the steering response, s (0: none; the rate limit still applies). Default 0.05; 0 – 10.</summary>
    public double SteeringLag { get; init; } = 0.05;

    /// <summary>Standard deviation of the Gaussian noise on each coordinate of <see cref="SimulatedVehicle.ReadPose"/>, mm. Default 0; 0 – 1000.</summary>
    public double PoseNoise { get; init; }

    /// <summary>Standard deviation of the Gaussian noise on the heading of <see cref="SimulatedVehicle.ReadPose"/>, rad. Default 0; 0 – 1.</summary>
    public double HeadingNoise { get; init; }

    /// <summary>Range of the obstacle sensor, mm; farther obstacles read as infinity. Default 5000; 1 – 100000.</summary>
    public double ObstacleSensorRange { get; init; } = 5000;

    /// <summary>Standard deviation of the Gaussian noise on obstacle distances, mm. Default 0; 0 – 1000.</summary>
    public double ObstacleSensorNoise { get; init; }

    /// <summary>Seed of the noise generators: the same seed gives the same run in virtual time. Default 0; any value.</summary>
    public int Seed { get; init; }

    /// <summary>The fixed physics integration step, ms. Default 1; 0.01 – 50.</summary>
    public double PhysicsStep { get; init; } = 1;

    /// <summary>Start position of the reference point (rear-axle centre), X, mm. Default 0; finite, within ±1e9.</summary>
    public double StartX { get; init; }

    /// <summary>Start position of the reference point (rear-axle centre), Y, mm. Default 0; finite, within ±1e9.</summary>
    public double StartY { get; init; }

    /// <summary>Start heading, rad, counter-clockwise from +X. Default 0; finite, within ±1000.</summary>
    public double StartHeading { get; init; }

    /// <summary>Lists every parameter that is out of range, one line each; empty when all are valid.</summary>
    /// <returns>The problems found.</returns>
    public IReadOnlyList<string> Validate()
    {
        var problems = new List<string>();
        Check(problems, Wheelbase, nameof(Wheelbase), 100, 20_000, "mm");
        Check(problems, Width, nameof(Width), 100, 10_000, "mm");
        Check(problems, FrontOverhang, nameof(FrontOverhang), 0, 10_000, "mm");
        Check(problems, RearOverhang, nameof(RearOverhang), 0, 10_000, "mm");
        Check(problems, MaxSpeed, nameof(MaxSpeed), 1, 20_000, "mm/s");
        Check(problems, MaxAcceleration, nameof(MaxAcceleration), 1, 50_000, "mm/s²");
        Check(problems, MaxDeceleration, nameof(MaxDeceleration), 1, 50_000, "mm/s²");
        Check(problems, MaxSteeringAngle, nameof(MaxSteeringAngle), 0.01, Math.PI / 2, "rad");
        Check(problems, MaxSteeringRate, nameof(MaxSteeringRate), 0.01, 100, "rad/s");
        Check(problems, SpeedLag, nameof(SpeedLag), 0, 10, "s");
        Check(problems, StandstillSpeed, nameof(StandstillSpeed), 0, 100, "mm/s");
        Check(problems, SteeringLag, nameof(SteeringLag), 0, 10, "s");
        Check(problems, PoseNoise, nameof(PoseNoise), 0, 1000, "mm");
        Check(problems, HeadingNoise, nameof(HeadingNoise), 0, 1, "rad");
        Check(problems, ObstacleSensorRange, nameof(ObstacleSensorRange), 1, 100_000, "mm");
        Check(problems, ObstacleSensorNoise, nameof(ObstacleSensorNoise), 0, 1000, "mm");
        Check(problems, PhysicsStep, nameof(PhysicsStep), 0.01, 50, "ms");
        Check(problems, StartX, nameof(StartX), -1e9, 1e9, "mm");
        Check(problems, StartY, nameof(StartY), -1e9, 1e9, "mm");
        Check(problems, StartHeading, nameof(StartHeading), -1000, 1000, "rad");
        return problems;
    }

    /// <summary>Throws when any parameter is out of range.</summary>
    /// <exception cref="ArgumentException">One or more parameters are out of range; the message lists each.</exception>
    public void ThrowIfInvalid()
    {
        IReadOnlyList<string> problems = Validate();
        if (problems.Count > 0)
        {
            throw new ArgumentException(
                $"SimulatedVehicleOptions: {problems.Count} parameter(s) out of range:{Environment.NewLine}  " + string.Join(Environment.NewLine + "  ", problems),
                "options");
        }
    }

    private static void Check(List<string> problems, double value, string name, double min, double max, string unit)
    {
        if (!(value >= min && value <= max))
        {
            problems.Add(string.Create(CultureInfo.InvariantCulture, $"{name} = {value} is out of range; it must be between {min} and {max} {unit}."));
        }
    }
}
