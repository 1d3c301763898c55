namespace ClumsyCore;

/// <summary>
/// The commanded state of one steering-wheel drive — wheel speed <see cref="vCmd"/> (mm/s) and
/// steering angle <see cref="angleCmd"/> (rad) — that a drive link (or the simulator) sends on.
/// </summary>
/// <remarks>
/// <para>Create it with <see cref="PilotBase.AddDrive"/>; it is a <see cref="DriveWriter"/>, so
/// <see cref="PilotBase.DriveStop"/> zeroes it and a stopping DriveTask cannot write it again.</para>
/// <para>Any thread may read or write. <see cref="Set"/> writes both values atomically;
/// <see cref="Read"/> reads both atomically.</para>
/// </remarks>
public sealed class DObject : DriveWriter
{
    /// <summary>Commanded wheel speed, mm/s.</summary>
    private double _v;

    /// <summary>Commanded steering angle, rad.</summary>
    private double _angle;

    internal DObject(PilotBase pilot, string name)
        : base(pilot, name)
    {
    }

    /// <summary>
    /// Commanded drive-wheel speed in mm/s (negative drives backwards). A write while a stop is in
    /// progress is refused (the value stays zero).
    /// </summary>
    /// <exception cref="ArgumentOutOfRangeException">Set to NaN or an infinity.</exception>
    public double vCmd
    {
        get => Read().Speed;
        set
        {
            RequireFinite(value, "speed", "mm/s");
            TryWrite(static st => st.Self._v = st.value, (Self: this, value));
        }
    }

    /// <summary>Commanded steering angle in radians (0 straight ahead, positive turns left).</summary>
    /// <exception cref="ArgumentOutOfRangeException">Set to NaN or an infinity.</exception>
    public double angleCmd
    {
        get => Read().Angle;
        set
        {
            RequireFinite(value, "angle", "radians");
            TryWrite(static st => st.Self._angle = st.value, (Self: this, value));
        }
    }

    /// <summary>Whether the drive commands no motion (speed 0). <see cref="DriveWriter.Zero"/> also sets the angle to 0.</summary>
    public override bool IsZero => Read().Speed == 0;

    /// <summary>Writes speed and angle atomically.</summary>
    /// <param name="speed">mm/s, finite.</param>
    /// <param name="angle">rad, finite.</param>
    /// <returns>True if written, false if refused because a stop is in progress.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A value is NaN or infinite.</exception>
    public bool Set(double speed, double angle)
    {
        RequireFinite(speed, nameof(speed), "mm/s");
        RequireFinite(angle, nameof(angle), "radians");
        return TryWrite(static s => s.Self.Store(s.speed, s.angle), (Self: this, speed, angle));
    }

    /// <summary>Reads speed and angle atomically.</summary>
    /// <returns>(mm/s, rad).</returns>
    public (double Speed, double Angle) Read()
    {
        lock (Pilot.GateLock)
        {
            return (_v, _angle);
        }
    }

    /// <inheritdoc/>
    protected override void ZeroCore()
    {
        _v = 0;
        _angle = 0;
    }

    private void RequireFinite(double value, string name, string unit)
    {
        if (!double.IsFinite(value))
        {
            throw new ArgumentOutOfRangeException(name, value, $"Drive '{Name}': the {name} command must be a finite number of {unit}.");
        }
    }

    private void Store(double speed, double angle)
    {
        _v = speed;
        _angle = angle;
    }
}
