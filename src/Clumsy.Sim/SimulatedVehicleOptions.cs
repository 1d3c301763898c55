using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim;

/// <summary>
/// The parameters of a <see cref="SimulatedVehicle"/>: geometry, actuator limits and lag, the
/// localisation (rate, latency, noise, jumps), odometry, wheel slip and steering backlash, the random
/// seed, the physics step and the start pose. Every property has a documented default and range;
/// <see cref="SimulatedVehicle"/> checks them all once, in its constructor, and refuses out-of-range
/// values with one exception that lists every problem.
/// </summary>
/// <remarks>
/// <para>Units: mm, mm/s, mm/s², rad, rad/s; time constants in seconds, the physics step and the
/// localisation's latency in ms, rates in Hz.</para>
/// <para><b>Realistic by default.</b> <see cref="Default"/> is a plant like a real one: a laser
/// localisation at 12.5 Hz with 40 ms latency, 2 mm and 0.002 rad of noise and an occasional jump of
/// 3 mm; odometry that reads 0.2 % long; sideslip in curves; 0.005 rad of backlash in the steering.
/// <see cref="Ideal"/> turns all of that off (a fresh, exact pose at every reading), for tests of the
/// engine rather than of control quality.</para>
/// </remarks>
public sealed record SimulatedVehicleOptions
{
    /// <summary>The defaults: a realistic vehicle (see remarks).</summary>
    public static SimulatedVehicleOptions Default { get; } = new();

    /// <summary>
    /// The defaults with every imperfection of sensing and mechanics off: no localisation rate,
    /// latency, noise or jumps (each reading is the exact pose now), exact odometry, no slip, no
    /// backlash. Actuator limits and lag stay as in <see cref="Default"/>.
    /// </summary>
    public static SimulatedVehicleOptions Ideal { get; } = new()
    {
        LocalizationRate = 0,
        LocalizationLatency = 0,
        LocalizationJumpProbability = 0,
        PoseNoise = 0,
        HeadingNoise = 0,
        LateralSlip = 0,
        SteeringBacklash = 0,
        OdometryError = 0,
    };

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

    /// <summary>Standard deviation of the Gaussian noise on each coordinate of a localisation fix, mm. Default 2; 0 – 1000.</summary>
    public double PoseNoise { get; init; } = 2;

    /// <summary>Standard deviation of the Gaussian noise on the heading of a localisation fix, rad. Default 0.002; 0 – 1.</summary>
    public double HeadingNoise { get; init; } = 0.002;

    /// <summary>
    /// How often the localisation reports a fix, Hz (a laser localisation: 10 – 25). Default 12.5; 0 – 1000.
    /// 0: no rate and no latency, every <see cref="SimulatedVehicle.ReadPose"/> is a fresh fix of the
    /// pose now (with <see cref="PoseNoise"/>), as a perfect localisation would give.
    /// </summary>
    public double LocalizationRate { get; init; } = 12.5;

    /// <summary>How old a fix is when it is reported: the time from the scan to the fix, ms. Default 40; 0 – 1000.</summary>
    public double LocalizationLatency { get; init; } = 40;

    /// <summary>
    /// The chance at each fix that the localisation jumps (re-matches its map a little elsewhere),
    /// 0 – 1. Default 0.01 (about every 8 s at 12.5 Hz).
    /// </summary>
    public double LocalizationJumpProbability { get; init; } = 0.01;

    /// <summary>After a jump the localisation is off by this distance, in a random direction, until the next jump, mm. Default 3; 0 – 1000.</summary>
    public double LocalizationJump { get; init; } = 3;

    /// <summary>
    /// Weight of each new fix in the pose the movements read, which is the odometry pose corrected by
    /// the fixes (<see cref="PoseEstimator"/>): 0 – 1. Default 0.5. 0: no odometry,
    /// <see cref="SimulatedVehicle.ReadPose"/> returns the last fix as it is, late by its latency and
    /// up to one period old. Ignored when <see cref="LocalizationRate"/> is 0.
    /// </summary>
    public double OdometryFusionGain { get; init; } = 0.5;

    /// <summary>Relative error of the odometry's distance (a worn or mis-measured wheel): 0.002 reads 0.2 % long. Default 0.002; −0.1 – 0.1.</summary>
    public double OdometryError { get; init; } = 0.002;

    /// <summary>
    /// Sideslip in curves: the angle by which the vehicle's motion slips outwards, per g (9.81 m/s²)
    /// of lateral acceleration, rad. Default 0.1 (0.25° at 0.044 g, 800 mm/s on a 1.5 m arc); 0 – 5.
    /// The odometry does not see it.
    /// </summary>
    public double LateralSlip { get; init; } = 0.1;

    /// <summary>
    /// Play between the steering motor and the wheel, rad: the wheel's angle stays within half of it
    /// either side of the motor's, and only follows when the motor pushes it. The steering encoder
    /// (<see cref="SimulatedVehicle.ReadSteeringAngle"/>) sits on the motor. Default 0.005; 0 – 0.2.
    /// </summary>
    public double SteeringBacklash { get; init; } = 0.005;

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
    public IReadOnlyList<string> Validate() => [.. Problems().Select(p => p.Problem + ".")];

    /// <summary>Every parameter that is out of range, with its name, value and range; empty when all are valid.</summary>
    /// <returns>The problems found.</returns>
    internal IReadOnlyList<ParameterRangeError> Problems()
    {
        var problems = new List<ParameterRangeError>();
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
        Check(problems, LocalizationRate, nameof(LocalizationRate), 0, 1000, "Hz");
        Check(problems, LocalizationLatency, nameof(LocalizationLatency), 0, 1000, "ms");
        Check(problems, LocalizationJumpProbability, nameof(LocalizationJumpProbability), 0, 1, "(a probability)");
        Check(problems, LocalizationJump, nameof(LocalizationJump), 0, 1000, "mm");
        Check(problems, OdometryFusionGain, nameof(OdometryFusionGain), 0, 1, "(a weight)");
        Check(problems, OdometryError, nameof(OdometryError), -0.1, 0.1, "(a ratio)");
        Check(problems, LateralSlip, nameof(LateralSlip), 0, 5, "rad per g");
        Check(problems, SteeringBacklash, nameof(SteeringBacklash), 0, 0.2, "rad");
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

    private static void Check(List<ParameterRangeError> problems, double value, string name, double min, double max, string unit)
    {
        if (!(value >= min && value <= max))
        {
            problems.Add(new(name, value, min, max, string.Create(CultureInfo.InvariantCulture, $"{name} = {value} is out of range; it must be between {min} and {max} {unit}")));
        }
    }
}
