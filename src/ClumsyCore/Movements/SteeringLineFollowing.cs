namespace ClumsyCore;

/// <summary>
/// Drives a steering-wheel AGV along the straight line from (<see cref="srcX"/>, <see cref="srcY"/>)
/// to (<see cref="dstX"/>, <see cref="dstY"/>) at up to <see cref="basespeed"/> and stops at the
/// destination: the seed's movement.
/// </summary>
/// <remarks>
/// <para><b>Vehicle.</b> A tricycle-type AGV: one steered drive wheel at <see cref="wheelbase"/> in
/// front of a fixed rear axle. The pose (<see cref="PilotBase.ReadPose"/>) is the centre of the
/// rear axle; the drive (<see cref="PilotBase.DObject"/>) takes the speed of the drive wheel along
/// its own direction (mm/s) and the steering angle (rad, positive turns left).</para>
/// <para><b>Lateral control: pure pursuit</b> (R. C. Coulter, <i>Implementation of the Pure Pursuit
/// Path Tracking Algorithm</i>, Carnegie Mellon University, CMU-RI-TR-92-01, 1992). Each cycle the
/// goal point is taken on the line <see cref="lookahead"/> beyond the vehicle's projection onto it,
/// in the direction of travel. The arc through the rear-axle centre and the goal point, tangent to
/// the direction of motion, has curvature <c>κ = 2·sin α / l</c> (α: bearing of the goal point
/// relative to the direction of motion, l: distance to it; Coulter's <c>γ = 2x/l²</c>), and the
/// steering angle that drives the rear axle on that arc is <c>δ = atan(L·κ)</c>. On a straight line
/// the linearised closed loop is, per distance travelled, a second-order system with natural
/// frequency <c>√2 / lookahead</c> and damping 0.707, independent of speed: a 50 mm offset decays to
/// a few mm within about two lookahead distances, without overshoot worth speaking of.</para>
/// <para><b>Reverse.</b> With a negative <see cref="basespeed"/> the vehicle travels from src to dst
/// rear-first (its heading points from dst towards src). The controller then works in the frame of
/// motion (heading + π), where the rear axle again leads with the same kinematics except for the
/// sign of the yaw rate, so the steering angle is the forward law's with its sign changed; the
/// accuracy is the same both ways.</para>
/// <para><b>Speed.</b> The reference-point speed is the least of: the ramp from the previous command
/// by <see cref="acceleration"/>, <c>√(2·deceleration·(remaining − creep zone))</c>, and
/// |<see cref="basespeed"/>|; it never drops below <see cref="creepSpeed"/> before the goal, so the
/// vehicle arrives slowly instead of stalling short. The drive wheel is commanded
/// <c>v / cos δ</c>, since only its component along the vehicle moves the rear axle. When the
/// remaining along-track distance is at most <see cref="goalTolerance"/> (or the destination is
/// passed), the movement commands speed 0 and ends.</para>
/// <para>Like every movement it never sleeps or blocks: one <c>yield return</c> per control cycle.</para>
/// </remarks>
/// <example><code>
/// DriveTask.WaitDriveTask(new SteeringLineFollowing {
///     srcX = sx, srcY = sy, dstX = dx, dstY = dy, basespeed = 600 }.Follow());
/// </code></example>
public sealed class SteeringLineFollowing : MovementDefinition
{
    /// <summary>Largest |basespeed| accepted, mm/s.</summary>
    public const double MaxBaseSpeed = 5000;

    /// <summary>Below this length (mm) src and dst count as the same point.</summary>
    private const double MinLineLength = 1e-3;

    /// <summary>Start of the line, X, mm. Required; finite.</summary>
    public double srcX { get; init; } = double.NaN;

    /// <summary>Start of the line, Y, mm. Required; finite.</summary>
    public double srcY { get; init; } = double.NaN;

    /// <summary>End of the line (where the vehicle stops), X, mm. Required; finite.</summary>
    public double dstX { get; init; } = double.NaN;

    /// <summary>End of the line (where the vehicle stops), Y, mm. Required; finite.</summary>
    public double dstY { get; init; } = double.NaN;

    /// <summary>
    /// Cruising speed of the reference point, mm/s; negative drives in reverse (rear first) from src
    /// to dst. Default: <see cref="Configuration.basicSpeed"/> of the configuration in force when
    /// <see cref="Follow"/> is called (a running movement keeps it); not 0, |basespeed| ≤ 5000.
    /// </summary>
    public double basespeed { get; init; } = double.NaN;

    /// <summary>Speed-up limit of the command, mm/s². Default 400; 1 – 10000.</summary>
    public double acceleration { get; init; } = 400;

    /// <summary>Slow-down rate the stop is planned with, mm/s². Default 400; 1 – 10000.</summary>
    public double deceleration { get; init; } = 400;

    /// <summary>
    /// Pure-pursuit look-ahead distance along the line, mm. Default 400; 50 – 20000. Shorter converges
    /// faster but amplifies pose noise and actuator lag.
    /// </summary>
    public double lookahead { get; init; } = 400;

    /// <summary>Largest steering angle commanded, rad. Default 1.2; 0.01 – π/2 (exclusive).</summary>
    public double maxSteer { get; init; } = 1.2;

    /// <summary>
    /// The movement ends when the along-track distance left is at most this, mm. Default 1; 0.1 – 500.
    /// </summary>
    public double goalTolerance { get; init; } = 1;

    /// <summary>
    /// Speed of the final approach, mm/s (capped at |basespeed|). Default 30; 1 – 1000. The last
    /// <c>max(20 mm, 2·goalTolerance)</c> are driven at this speed, so the vehicle stops where it is told
    /// even with a slow drive.
    /// </summary>
    public double creepSpeed { get; init; } = 30;

    /// <summary>
    /// Distance from the rear axle (the pose's reference point) to the steered wheel, mm; 100 – 20000.
    /// Default: the pilot's <see cref="PilotBase.Wheelbase"/>.
    /// </summary>
    public double wheelbase { get; init; } = double.NaN;

    /// <summary>The movement sequence for <see cref="DriveTask"/>.</summary>
    /// <returns>A sequence that follows the line and ends standing at dst.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A parameter is not a finite number or out of range (the message names it).</exception>
    /// <exception cref="ArgumentException">src equals dst.</exception>
    /// <exception cref="InvalidOperationException">No pilot was given and there is no default pilot.</exception>
    public IEnumerable<bool> Follow()
    {
        RequireFinite(srcX, nameof(srcX), "mm");
        RequireFinite(srcY, nameof(srcY), "mm");
        RequireFinite(dstX, nameof(dstX), "mm");
        RequireFinite(dstY, nameof(dstY), "mm");
        double speed = double.IsNaN(basespeed) ? Configuration.conf.basicSpeed : basespeed;
        RequireFinite(speed, nameof(basespeed), "mm/s");
        if (speed == 0 || Math.Abs(speed) > MaxBaseSpeed)
        {
            throw ParameterRange.OutOfRange(nameof(basespeed), speed, $"SteeringLineFollowing.basespeed must be non-zero and within ±{MaxBaseSpeed} mm/s (negative drives in reverse); it is {speed}", -MaxBaseSpeed, MaxBaseSpeed);
        }

        RequireRange(acceleration, nameof(acceleration), 1, 10_000, "mm/s²");
        RequireRange(deceleration, nameof(deceleration), 1, 10_000, "mm/s²");
        RequireRange(lookahead, nameof(lookahead), 50, 20_000, "mm");
        RequireRange(goalTolerance, nameof(goalTolerance), 0.1, 500, "mm");
        RequireRange(creepSpeed, nameof(creepSpeed), 1, 1000, "mm/s");
        if (!double.IsNaN(wheelbase))
        {
            RequireRange(wheelbase, nameof(wheelbase), 100, 20_000, "mm");
        }
        if (!(maxSteer >= 0.01 && maxSteer < Math.PI / 2))
        {
            throw ParameterRange.OutOfRange(nameof(maxSteer), maxSteer, $"SteeringLineFollowing.maxSteer must be at least 0.01 rad and less than π/2 rad; it is {maxSteer}", 0.01, Math.PI / 2);
        }

        double dx = dstX - srcX;
        double dy = dstY - srcY;
        double length = Math.Sqrt((dx * dx) + (dy * dy));
        if (!(length >= MinLineLength))
        {
            throw ParameterRange.Invalid(nameof(dstX), $"SteeringLineFollowing: src equals dst (srcX, srcY) = (dstX, dstY) = ({srcX}, {srcY}); there is no line to follow");
        }

        PilotBase pilot = ResolvePilot();
        var line = new Line(srcX, srcY, dx / length, dy / length, length);
        double wb = double.IsNaN(wheelbase) ? pilot.Wheelbase : wheelbase;
        ParameterRange.Require(wb, GetType().Name, "wheelbase (from the pilot)", 100, 20_000, "mm", parameter: nameof(wheelbase));
        return Bind(pilot, Run(pilot, line, new Tuning(this, wb, speed)));
    }

    private static IEnumerable<bool> Run(PilotBase pilot, Line line, Tuning t)
    {
        DObject drive = pilot.DObject;
        DriveClock clock = pilot.Clock;
        double direction = Math.Sign(t.BaseSpeed);
        double cruise = Math.Abs(t.BaseSpeed);
        double creep = Math.Min(t.CreepSpeed, cruise);
        double creepZone = Math.Max(20, 2 * t.GoalTolerance);
        double speed = 0;   // |reference-point speed| commanded last cycle, mm/s
        long last = long.MinValue;
        while (true)
        {
            Pose pose = pilot.ReadPose();
            if (!pose.IsFinite)
            {
                throw new InvalidOperationException($"SteeringLineFollowing: the vehicle's pose is not finite ({pose.X}, {pose.Y}, {pose.Heading}); refusing to steer on it.");
            }

            long now = clock.Timestamp;
            double dt = last == long.MinValue ? 0 : Math.Clamp((now - last) / 1e9, 0, 0.2);
            last = now;

            // Along-track progress and cross-track error (positive left of the line).
            double rx = pose.X - line.X0;
            double ry = pose.Y - line.Y0;
            double progress = (rx * line.Ux) + (ry * line.Uy);
            double remaining = line.Length - progress;
            if (remaining <= t.GoalTolerance)
            {
                drive.Set(0, drive.Read().Angle);
                yield break;
            }

            double steer = PurePursuit(pose, line, progress, direction, t);

            // Speed profile: ramp up, cruise, plan the stop, creep the last few mm.
            double ramp = speed + (t.Acceleration * dt);
            double brake = Math.Sqrt(2 * t.Deceleration * Math.Max(0, remaining - creepZone));
            speed = Math.Max(Math.Min(Math.Min(ramp, cruise), Math.Max(brake, creep)), 0);
            if (dt == 0)
            {
                speed = 0; // first cycle: set the wheel's angle before moving
            }

            double wheelSpeed = direction * speed / Math.Max(Math.Cos(steer), 0.2);
            drive.Set(wheelSpeed, steer);
            yield return true;
        }
    }

    /// <summary>The pure-pursuit steering angle for the current pose, rad.</summary>
    private static double PurePursuit(Pose pose, Line line, double progress, double direction, Tuning t)
    {
        // Goal point on the (infinite) line, lookahead beyond the projection, in the direction of travel.
        double along = progress + t.Lookahead;
        double gx = line.X0 + (line.Ux * along) - pose.X;
        double gy = line.Y0 + (line.Uy * along) - pose.Y;
        double l = Math.Sqrt((gx * gx) + (gy * gy));

        // Direction of motion: the heading, or the heading + π when reversing.
        double motion = direction > 0 ? pose.Heading : pose.Heading + Math.PI;
        double alpha = Math.IEEERemainder(Math.Atan2(gy, gx) - motion, 2 * Math.PI);
        double curvature = 2 * Math.Sin(alpha) / l;
        double steerMotion = Math.Atan(t.Wheelbase * curvature);

        // Reversing turns the yaw rate's sign for the same wheel angle.
        double steer = direction * steerMotion;
        return Math.Clamp(steer, -t.MaxSteer, t.MaxSteer);
    }

    /// <summary>The line: origin, unit direction, length.</summary>
    private readonly record struct Line(double X0, double Y0, double Ux, double Uy, double Length);

    /// <summary>A snapshot of the tuning, taken when the sequence is made.</summary>
    private sealed class Tuning(SteeringLineFollowing m, double wheelbase, double baseSpeed)
    {
        public double BaseSpeed { get; } = baseSpeed;

        public double Acceleration { get; } = m.acceleration;

        public double Deceleration { get; } = m.deceleration;

        public double Lookahead { get; } = m.lookahead;

        public double MaxSteer { get; } = m.maxSteer;

        public double GoalTolerance { get; } = m.goalTolerance;

        public double CreepSpeed { get; } = m.creepSpeed;

        public double Wheelbase { get; } = wheelbase;
    }
}
