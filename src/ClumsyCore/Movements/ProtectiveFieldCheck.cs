namespace ClumsyCore;

/// <summary>
/// A stop condition whose threshold grows with speed, as a safety laser scanner switches its
/// protective field by speed: it fires when the obstacle reading is within the distance the vehicle
/// needs to stop from the speed it has now, so a static obstacle on the path is never touched at any
/// speed, and a slow vehicle is not stopped far from it.
/// </summary>
/// <remarks>
/// <para><b>Threshold</b>, each poll: <c>v·(reaction + age + brakeLag) + v²/(2·deceleration) + margin</c>,
/// with <c>v</c> the speed now (the larger of the speed measured from the pose over the last
/// 100 ms and the speed commanded to the first drive, so a vehicle speeding up is not underestimated),
/// <c>reaction</c> one control cycle (the poll that fires runs up to a cycle after the reading),
/// <c>age</c> how old the reading is, <c>brakeLag</c> how long the drive takes to start braking once
/// commanded 0, and <c>deceleration</c> the braking the vehicle surely achieves.</para>
/// <para><b>Fail-safe</b>, as <see cref="ObstacleCloseCheck"/>: a missing, non-numeric or stale reading
/// counts as an obstacle.</para>
/// <para>Like every condition it never blocks: one <c>yield return</c> per poll; nothing is allocated per poll.</para>
/// </remarks>
public sealed class ProtectiveFieldCheck : MovementDefinition
{
    /// <summary>The braking the vehicle surely achieves once stopped, mm/s². Default 1000; 50 – 20000.</summary>
    public double deceleration { get; init; } = 1000;

    /// <summary>How long the drive takes to start braking once commanded 0, ms. Default 100; 0 – 2000.</summary>
    public double brakeLag { get; init; } = 100;

    /// <summary>Added to the stopping distance, mm. Default 100; 0 – 5000.</summary>
    public double margin { get; init; } = 100;

    /// <summary>A reading older than this counts as an obstacle, ms. Default 200; 1 – 60000.</summary>
    public double staleAfter { get; init; } = 200;

    /// <summary>The threshold of the last poll, mm (for displays and tests).</summary>
    public double LastThreshold { get; private set; }

    /// <summary>Why it fired, in words, once it has.</summary>
    public string? LastCause { get; private set; }

    /// <summary>The condition sequence for <see cref="DriveTask.DoUntil(IEnumerable{bool})"/>.</summary>
    /// <returns>A sequence yielding false while the way is clear within the stopping distance, true when it is not.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A parameter is out of range (the message names it).</exception>
    /// <exception cref="InvalidOperationException">No pilot.</exception>
    public IEnumerable<bool> Get()
    {
        RequireRange(deceleration, nameof(deceleration), 50, 20_000, "mm/s²");
        RequireRange(brakeLag, nameof(brakeLag), 0, 2000, "ms");
        RequireRange(margin, nameof(margin), 0, 5000, "mm");
        RequireRange(staleAfter, nameof(staleAfter), 1, 60_000, "ms");
        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Poll(pilot, Configuration.conf.DriveTaskInterval / 1000.0));
    }

    private IEnumerable<bool> Poll(PilotBase pilot, double reaction)
    {
        long staleNs = (long)(staleAfter * DriveClock.NanosecondsPerMillisecond);
        const long window = 100 * DriveClock.NanosecondsPerMillisecond;
        double lag = brakeLag / 1000;
        Pose anchor = pilot.ReadPose();
        double measured = 0;
        while (true)
        {
            long now = pilot.Clock.Timestamp;
            Pose pose = pilot.ReadPose();
            long dt = pose.Timestamp - anchor.Timestamp;
            if (dt >= window)
            {
                double dx = pose.X - anchor.X;
                double dy = pose.Y - anchor.Y;
                measured = Math.Sqrt((dx * dx) + (dy * dy)) / (dt / 1e9);
                anchor = pose;
            }

            (double cmd, double angle) = pilot.DObject.Read();
            double v = Math.Max(measured, Math.Abs(cmd * Math.Cos(angle)));
            ObstacleReading r = pilot.ReadObstacle();
            long age = now - r.Timestamp;
            double threshold = (v * (reaction + (Math.Max(0, age) / 1e9) + lag)) + (v * v / (2 * deceleration)) + margin;
            LastThreshold = threshold;
            string? cause =
                !r.Valid ? "no obstacle reading" :
                double.IsNaN(r.Distance) ? "the obstacle reading is not a number" :
                age > staleNs ? $"the obstacle reading is {age / 1e6:0.#} ms old" :
                r.Distance <= threshold ? $"obstacle at {r.Distance:0} mm within the protective field of {threshold:0} mm at {v:0} mm/s" :
                null;
            if (cause is not null)
            {
                LastCause = cause;
                yield return true;
                yield break;
            }

            yield return false;
        }
    }
}
