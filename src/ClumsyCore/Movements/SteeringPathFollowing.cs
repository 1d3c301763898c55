namespace ClumsyCore;

/// <summary>
/// Drives a steering-wheel AGV along an <see cref="AgvPath"/> — lines, circular arcs and NURBS curves —
/// at up to <see cref="basespeed"/>, slowing into curves by itself, and stops at the path's end.
/// </summary>
/// <remarks>
/// <para><b>Vehicle.</b> As <see cref="SteeringLineFollowing"/>: one steered drive wheel at
/// <see cref="wheelbase"/> in front of a fixed rear axle; the pose is the rear-axle centre.</para>
/// <para><b>Lateral control.</b> Path curvature as feed-forward plus feedback on the cross-track and
/// heading errors: <c>κ = κ_path − (2/l)·sin(θₑ + atan(e/l))</c> with <c>l</c> = <see cref="lookahead"/>,
/// <c>e</c> the signed distance from the path (left positive) and <c>θₑ</c> the heading error; for small
/// errors that is <c>κ_path − (2/l²)·e − (2/l)·θₑ</c>, and far from the path the vehicle heads back to
/// it at no more than 90° instead of circling.
/// Linearised, the error obeys <c>e'' + (2/l)e' + (2/l²)e = 0</c> per distance travelled — the same
/// natural frequency √2/l and damping 0.707 as pure pursuit on a line (R. C. Coulter, CMU-RI-TR-92-01,
/// 1992), which it reduces to there; unlike pure pursuit it does not cut curves, because the path's
/// own curvature, read <see cref="curvaturePreview"/> seconds ahead to cover the steering's lag, is
/// commanded directly. The wheel angle is <c>atan(L·κ)</c>, with its sign changed in reverse (the
/// controller works in the frame of motion, as the line movement does).</para>
/// <para><b>Pose.</b> The movement steers on <see cref="PilotBase.ReadPose"/> each cycle. A real
/// localisation is slow and late (12.5 Hz, 40 ms), so the pose between its fixes is estimated from
/// odometry in the pilot layer, not in each movement: the pilot feeds its odometry and the fixes to a
/// <see cref="PoseEstimator"/>, which applies each late fix at the instant it was measured and carries
/// it forward with the odometry (its remarks say how), and reports the result as its pose. The
/// simulator does exactly that; a movement therefore sees a pose that is current at every cycle, with
/// any pilot that does the same.</para>
/// <para><b>Sharp joints.</b> Where two pieces meet at an angle (not tangent-continuous) the path is
/// rounded with an arc tangent to both (<see cref="AgvPath.WithRoundedCorners"/>) of radius
/// <c>max(L / tan(0.75·maxSteer), lookahead / 2)</c>, smaller where the pieces are short, and the speed
/// profile slows the vehicle for that arc like for any curve.</para>
/// <para><b>Speed profile.</b> Computed once when the sequence is made, per 5 mm sample: at most
/// |<see cref="basespeed"/>|, at most <c>√(a_lat / |κ|)</c> (<see cref="lateralAcceleration"/>) over the
/// look-ahead window ahead (so it slows before a curve, not in it), a sharp joint taken as a turn of
/// radius <c>l / (2·tan(Δθ/2))</c>, and a backward pass so that every slow-down respects
/// <see cref="deceleration"/>; the end is approached at <see cref="creepSpeed"/>. Each cycle the command
/// ramps up by at most <see cref="acceleration"/>. When the distance left along the path (beyond its
/// end: along its last tangent) is at most <see cref="goalTolerance"/> the movement commands speed 0
/// and ends.</para>
/// <para><b>Cost.</b> The projection on the path searches from the last cycle's sample; nothing is
/// allocated per cycle. Like every movement it never sleeps: one <c>yield return</c> per control cycle.</para>
/// </remarks>
/// <example><code>
/// var path = new AgvPath(PathSegment.Line(0, 0, 4000, 0), PathSegment.Arc(4000, 1500, 1500, -Math.PI / 2, 0));
/// DriveTask.WaitDriveTask(new SteeringPathFollowing { path = path, basespeed = 800 }.Follow());
/// </code></example>
public sealed class SteeringPathFollowing : MovementDefinition
{
    /// <summary>The path to follow. Required.</summary>
    public AgvPath? path { get; init; }

    /// <summary>
    /// Cruising speed of the reference point, mm/s; negative drives in reverse (rear first) along the
    /// path. Default: <see cref="Configuration.basicSpeed"/>; not 0, |basespeed| ≤ 5000.
    /// </summary>
    public double basespeed { get; init; } = double.NaN;

    /// <summary>Speed-up limit of the command, mm/s². Default 400; 1 – 10000.</summary>
    public double acceleration { get; init; } = 400;

    /// <summary>Slow-down rate the profile is planned with, mm/s². Default 400; 1 – 10000.</summary>
    public double deceleration { get; init; } = 400;

    /// <summary>Largest lateral acceleration in curves, mm/s². Default 400; 10 – 10000.</summary>
    public double lateralAcceleration { get; init; } = 400;

    /// <summary>Feedback length of the lateral controller, mm (see remarks). Default 400; 50 – 20000.</summary>
    public double lookahead { get; init; } = 400;

    /// <summary>How far ahead in time the path's curvature is read, s (the steering's lag). Default 0.1; 0 – 1.</summary>
    public double curvaturePreview { get; init; } = 0.1;

    /// <summary>Largest steering angle commanded, rad. Default 1.2; 0.01 – π/2 (exclusive).</summary>
    public double maxSteer { get; init; } = 1.2;

    /// <summary>The movement ends when the distance left is at most this, mm. Default 1; 0.1 – 500.</summary>
    public double goalTolerance { get; init; } = 1;

    /// <summary>Speed of the final approach and the least speed before it, mm/s. Default 30; 1 – 1000.</summary>
    public double creepSpeed { get; init; } = 30;

    /// <summary>Rear axle to steered wheel, mm; 100 – 20000. Default: the pilot's <see cref="PilotBase.Wheelbase"/>.</summary>
    public double wheelbase { get; init; } = double.NaN;

    /// <summary>The movement sequence for <see cref="DriveTask"/>.</summary>
    /// <returns>A sequence that follows the path and ends standing at its end.</returns>
    /// <exception cref="ArgumentNullException"><see cref="path"/> is not set.</exception>
    /// <exception cref="ArgumentOutOfRangeException">A parameter is not a finite number or out of range (the message names it).</exception>
    /// <exception cref="InvalidOperationException">No pilot was given and there is no default pilot.</exception>
    public IEnumerable<bool> Follow()
    {
        AgvPath p = path ?? throw new ArgumentNullException(nameof(path), "SteeringPathFollowing.path is required: the path to follow.");
        double speed = double.IsNaN(basespeed) ? Configuration.conf.basicSpeed : basespeed;
        RequireFinite(speed, nameof(basespeed), "mm/s");
        if (speed == 0 || Math.Abs(speed) > SteeringLineFollowing.MaxBaseSpeed)
        {
            throw ParameterRange.OutOfRange(nameof(basespeed), speed, $"SteeringPathFollowing.basespeed must be non-zero and within ±{SteeringLineFollowing.MaxBaseSpeed} mm/s (negative drives in reverse); it is {speed}", -SteeringLineFollowing.MaxBaseSpeed, SteeringLineFollowing.MaxBaseSpeed);
        }

        RequireRange(acceleration, nameof(acceleration), 1, 10_000, "mm/s²");
        RequireRange(deceleration, nameof(deceleration), 1, 10_000, "mm/s²");
        RequireRange(lateralAcceleration, nameof(lateralAcceleration), 10, 10_000, "mm/s²");
        RequireRange(lookahead, nameof(lookahead), 50, 20_000, "mm");
        RequireRange(curvaturePreview, nameof(curvaturePreview), 0, 1, "s");
        RequireRange(goalTolerance, nameof(goalTolerance), 0.1, 500, "mm");
        RequireRange(creepSpeed, nameof(creepSpeed), 1, 1000, "mm/s");
        if (!(maxSteer >= 0.01 && maxSteer < Math.PI / 2))
        {
            throw ParameterRange.OutOfRange(nameof(maxSteer), maxSteer, $"SteeringPathFollowing.maxSteer must be at least 0.01 rad and less than π/2 rad; it is {maxSteer}", 0.01, Math.PI / 2);
        }

        PilotBase pilot = ResolvePilot();
        double wb = double.IsNaN(wheelbase) ? pilot.Wheelbase : wheelbase;
        RequireRange(wb, "wheelbase", 100, 20_000, "mm");
        var tuning = new Tuning(this, speed, wb);

        // A sharp joint cannot be driven as drawn by a vehicle that steers a wheel: it is rounded with
        // the tightest arc the steering comfortably takes (three quarters of maxSteer), or the look-ahead's half.
        AgvPath followed = p.WithRoundedCorners(Math.Max(wb / Math.Tan(0.75 * maxSteer), lookahead / 2));
        return Bind(pilot, Run(pilot, followed, tuning, Profile(followed, tuning)));
    }

    /// <summary>The speed limit at each sample (curvature, sharp joints, deceleration to the end), mm/s.</summary>
    internal static double[] Profile(AgvPath p, in Tuning t)
    {
        int n = p.Count;
        ReadOnlySpan<double> s = p.S;
        ReadOnlySpan<double> k = p.Curvature;
        double cruise = Math.Abs(t.BaseSpeed);
        var limit = new double[n];

        // Curvature seen by the vehicle: the largest |κ| from each sample to one look-ahead beyond it
        // (the vehicle must already be slow when the curve begins), sharp joints as tight turns.
        var effective = new double[n];
        for (int i = 0; i < n; i++)
        {
            effective[i] = Math.Abs(k[i]);
        }

        foreach (int j in p.SharpJoints)
        {
            double before = p.Heading[Math.Max(0, j - 1)];
            double after = p.Heading[Math.Min(n - 1, j + 1)];
            double turn = Math.Abs(Math.IEEERemainder(after - before, 2 * Math.PI));
            effective[j] = Math.Max(effective[j], 2 * Math.Tan(Math.Min(turn, 3.0) / 2) / t.Lookahead);
        }

        var window = new double[n];
        int hi = 0;
        for (int i = 0; i < n; i++)
        {
            // The window [s_i − lookahead/4, s_i + lookahead]: ahead mostly, a little behind for the exit.
            double m = 0;
            int lo = i;
            while (lo > 0 && s[i] - s[lo - 1] <= t.Lookahead / 4)
            {
                lo--;
            }

            hi = Math.Max(hi, i);
            while (hi + 1 < n && s[hi + 1] - s[i] <= t.Lookahead)
            {
                hi++;
            }

            for (int j = lo; j <= hi; j++)
            {
                m = Math.Max(m, effective[j]);
            }

            window[i] = m;
        }

        for (int i = 0; i < n; i++)
        {
            double curve = window[i] > 1e-9 ? Math.Sqrt(t.LateralAcceleration / window[i]) : double.PositiveInfinity;
            limit[i] = Math.Max(Math.Min(cruise, curve), t.CreepSpeed);
        }

        // Backward pass: every slow-down planned with the deceleration, ending at creep speed.
        double creepZone = Math.Max(20, 2 * t.GoalTolerance);
        limit[n - 1] = Math.Min(limit[n - 1], t.CreepSpeed);
        for (int i = n - 2; i >= 0; i--)
        {
            double ds = s[i + 1] - s[i];
            double toEnd = s[n - 1] - s[i];
            double end = toEnd <= creepZone ? t.CreepSpeed : double.PositiveInfinity;
            limit[i] = Math.Min(Math.Min(limit[i], end), Math.Sqrt((limit[i + 1] * limit[i + 1]) + (2 * t.Deceleration * ds)));
        }

        return limit;
    }

    private static IEnumerable<bool> Run(PilotBase pilot, AgvPath p, Tuning t, double[] limit)
    {
        DObject drive = pilot.DObject;
        DriveClock clock = pilot.Clock;
        double direction = Math.Sign(t.BaseSpeed);
        double kh = 2 / t.Lookahead;
        double creep = Math.Min(t.CreepSpeed, Math.Abs(t.BaseSpeed));
        (double endX, double endY) = p.End;
        double endHeading = p.Heading[p.Count - 1];
        double endUx = Math.Cos(endHeading);
        double endUy = Math.Sin(endHeading);
        int hint = 0;
        int previewHint = 0;
        double speed = 0;
        long last = long.MinValue;
        while (true)
        {
            Pose pose = pilot.ReadPose();
            if (!pose.IsFinite)
            {
                throw new InvalidOperationException($"SteeringPathFollowing: the vehicle's pose is not finite ({pose.X}, {pose.Y}, {pose.Heading}); refusing to steer on it.");
            }

            long now = clock.Timestamp;
            double dt = last == long.MinValue ? 0 : Math.Clamp((now - last) / 1e9, 0, 0.2);
            last = now;

            (double s, double e, int i) = p.Project(pose.X, pose.Y, ref hint);
            double remaining = p.Length - s;
            if (i >= p.Count - 2)
            {
                // At the last chord: measure along the final tangent, so passing the end ends the movement.
                remaining = ((endX - pose.X) * endUx) + ((endY - pose.Y) * endUy);
            }

            if (remaining <= t.GoalTolerance)
            {
                drive.Set(0, drive.Read().Angle);
                yield break;
            }

            // Heading error in the frame of motion (the heading + π when reversing).
            double motion = direction > 0 ? pose.Heading : pose.Heading + Math.PI;
            double headingError = Math.IEEERemainder(motion - p.Heading[i], 2 * Math.PI);
            previewHint = p.IndexAt(s + (speed * t.CurvaturePreview), Math.Max(previewHint, i));
            // Head back towards the path at atan(e/l) (at most 90°, so a large error cannot make it circle),
            // which linearises to the gains of the remarks.
            double curvature = p.Curvature[previewHint] - (kh * Math.Sin(headingError + Math.Atan(e / t.Lookahead)));
            double steer = Math.Clamp(direction * Math.Atan(t.Wheelbase * curvature), -t.MaxSteer, t.MaxSteer);

            // Ramp up by the acceleration, never above the profile at either end of this chord, never below creep once moving.
            double ramp = speed + (t.Acceleration * dt);
            double profile = Math.Min(limit[i], limit[Math.Min(i + 1, p.Count - 1)]);
            speed = Math.Min(ramp, Math.Max(profile, creep));
            if (dt == 0)
            {
                speed = 0; // first cycle: set the wheel's angle before moving
            }

            drive.Set(direction * speed / Math.Max(Math.Cos(steer), 0.2), steer);
            yield return true;
        }
    }

    /// <summary>A snapshot of the tuning, taken when the sequence is made.</summary>
    internal readonly struct Tuning(SteeringPathFollowing m, double baseSpeed, double wheelbase)
    {
        public double BaseSpeed { get; } = baseSpeed;

        public double Acceleration { get; } = m.acceleration;

        public double Deceleration { get; } = m.deceleration;

        public double LateralAcceleration { get; } = m.lateralAcceleration;

        public double Lookahead { get; } = m.lookahead;

        public double CurvaturePreview { get; } = m.curvaturePreview;

        public double MaxSteer { get; } = m.maxSteer;

        public double GoalTolerance { get; } = m.goalTolerance;

        public double CreepSpeed { get; } = m.creepSpeed;

        public double Wheelbase { get; } = wheelbase;
    }
}
